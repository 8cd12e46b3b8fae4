"""A finished run (its ``manifest.json``) reduced to its depth profiles, ``profiles.nc``.

The profiles (:func:`granflow.reduce.profiles.depth_profiles`) average the dumps of the
run's reduced segments (:func:`granflow.run.rundir.reduced_segments`) and carry the run's
time series (:func:`granflow.run.rundir.run_time_series`) and its provenance.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterable, Mapping

import xarray as xr

from granflow.core import provenance
from granflow.engine import verify
from granflow.engine.verify import IncompleteOutputError, check_finite
from granflow.model.scene import BED_TYPE, Scene
from granflow.reduce import profiles
from granflow.run.rundir import RunState, run_time_series, segment_file


def scene_profiles(scene: Scene, n_bed: int, atom_files: Iterable[str | Path],
                   contact_files: Iterable[str | Path], *, bin_width_over_d: float,
                   time_series: bool) -> xr.Dataset:
    """:func:`granflow.reduce.profiles.depth_profiles` of dumps of ``scene`` (``n_bed`` bed
    spheres): the reducer's arguments taken from the scene, in one place."""
    return profiles.depth_profiles(
        list(atom_files), list(contact_files), z0=scene.bed_top,
        bin_width=bin_width_over_d * scene.d, density=scene.material.density, dt=scene.dt,
        d=scene.d, bed_type=BED_TYPE, n_bed=n_bed, bed_diameter=scene.bed_diameter,
        steps_per_period=scene.steps_per_period,
        samples_per_period=scene.timing.samples_per_period, time_series=time_series)


def check_kept_dumps(manifest_path: str | Path) -> None:
    """Raise :class:`granflow.engine.verify.IncompleteOutputError` naming the first dump of a
    finished run's reduced segments that is missing, truncated or not the segment's whole
    run (the manifest says which segments, their steps and the scene's sampling)."""
    manifest_path = Path(manifest_path)
    manifest = json.loads(manifest_path.read_text())
    scene = Scene.from_dict(manifest["scene"])
    for seg in manifest["segments"]:
        if seg["index"] in manifest["reduced_segments"]:
            for name, every in ((seg["atom_dump"], scene.sample_every),
                                (seg["contact_dump"], scene.contact_sample_every)):
                path = manifest_path.parent / name
                if not path.is_file():
                    raise IncompleteOutputError(f"{path}: missing")
                verify.check_dump(path, seg["steps"], every)


def reduce_run(manifest_path: str | Path, out_path: str | Path, *, bin_width_over_d: float,
               config_subset: Mapping[str, Any] | None = None) -> xr.Dataset:
    """Depth profiles of a finished run, averaged over its averaging segments.

    A run that gave up unsteady is averaged over its last ``timing.average_time`` and
    carries ``steady = 0`` in its attributes; it is never passed off as steady. A dump
    holding NaN or inf raises :class:`granflow.engine.verify.BrokenRunError` and nothing is written.
    """
    manifest_path = Path(manifest_path)
    run_dir = manifest_path.parent
    manifest = json.loads(manifest_path.read_text())
    scene = Scene.from_dict(manifest["scene"])
    segments = manifest["segments"]
    chosen = [s for s in segments if s["index"] in manifest["reduced_segments"]]
    for seg in chosen:  # the time series of every segment was checked when it was made
        log_file = run_dir / segment_file(seg["index"], "log")
        check_finite(run_dir / seg["atom_dump"], log_file)
        check_finite(run_dir / seg["contact_dump"], log_file)
    ds = scene_profiles(scene, int(manifest["n_bed"]),
                        [run_dir / s["atom_dump"] for s in chosen],
                        [run_dir / s["contact_dump"] for s in chosen],
                        bin_width_over_d=bin_width_over_d, time_series=False)
    state = RunState.load(run_dir / "state.json")
    ts = run_time_series(scene, run_dir, state)
    ds = ds.merge(ts, combine_attrs="drop_conflicts")
    ds.attrs.update(provenance.attrs(manifest, config_subset))
    ds.attrs["averaged_segments"] = json.dumps([s["index"] for s in chosen])
    ds.attrs["theta_deg"] = scene.theta_deg
    ds.attrs["gamma"] = scene.vibration.gamma
    ds.attrs["n_particles"] = scene.n_particles
    ds.attrs["lambda_over_d"] = scene.bed.lambda_over_d
    provenance.write_dataset(ds, out_path)
    return ds
