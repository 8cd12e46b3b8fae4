"""Glue between a run directory and the science modules.

* :class:`SteadyController` decides, after every segment, from the run's time series
  (``profiles.time_series`` of that segment, appended to ``timeseries.nc``) and the steady
  test of ``steady.assess``, whether to keep going, to average, or to give up.
* :func:`reduce_run` turns a finished run (its ``manifest.json``) into ``profiles.nc``.
"""

from __future__ import annotations

import json
import math
import mmap
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import xarray as xr

from granflow import profiles, provenance, steady
from granflow.liggghts_input import BED_TYPE
from granflow.scene import G, Scene
from granflow.simulate import Action, RunState, _averaging_action

TIMESERIES = "timeseries.nc"


class BrokenRunError(RuntimeError):
    """A run's output cannot be trusted (NaN or inf in a dump); the message names the file."""


_NOT_FINITE = re.compile(rb"nan|inf", re.IGNORECASE)


def check_finite(path: str | Path, log_file: str | Path | None = None) -> None:
    """Raise :class:`BrokenRunError` if the text dump ``path`` holds a NaN or an inf.

    The dump readers would average such a value away (or into every bin); a broken
    simulation must never become a plausible profile. A byte scan, no parsing.
    """
    path = Path(path)
    if path.stat().st_size == 0:
        return
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mm:
        m = _NOT_FINITE.search(mm)
        if m is None:
            return
        line_no = mm[:m.start()].count(b"\n") + 1
        start = mm.rfind(b"\n", 0, m.start()) + 1
        end = mm.find(b"\n", m.end())
        line = mm[start:end if end >= 0 else len(mm)].decode(errors="replace").strip()
    where = f"; see {log_file}" if log_file else ""
    raise BrokenRunError(f"non-finite value in {path} line {line_no} ({line[:120]!r}): "
                         f"the simulation blew up{where}")


def _segment_log(run_dir: Path, atom_dump: str) -> Path:
    return run_dir / (Path(atom_dump).stem + ".log")


@dataclass(frozen=True)
class SteadyCriteria:
    """Steady-state tolerances (see :mod:`granflow.steady`), from the config's ``steady``."""

    window: float = steady.DEFAULT_WINDOW
    drift_tolerance: float = steady.DEFAULT_DRIFT_TOLERANCE
    uniformity_tolerance: float = steady.DEFAULT_UNIFORMITY_TOLERANCE
    v_floor_over_sqrt_gd: float = 0.01
    min_flow_time: float = 0.0

    def assess_kwargs(self, d: float) -> dict[str, float]:
        return {"window": self.window, "drift_tolerance": self.drift_tolerance,
                "uniformity_tolerance": self.uniformity_tolerance,
                "v_floor": self.v_floor_over_sqrt_gd * math.sqrt(G * d)}


def run_time_series(scene: Scene, run_dir: Path, state: RunState) -> xr.Dataset:
    """Time series of every finished segment, cached in ``timeseries.nc`` segment by segment."""
    path = run_dir / TIMESERIES
    parts: list[xr.Dataset] = []
    done: set[int] = set()
    if path.exists():
        with xr.open_dataset(path) as cached:
            cached = cached.load()
        done = set(json.loads(cached.attrs.get("segments", "[]")))
        parts.append(cached)
    new = [s for s in state.segments if s.index not in done]
    for seg in new:
        check_finite(run_dir / seg.atom_dump, _segment_log(run_dir, seg.atom_dump))
        ts = profiles.time_series([run_dir / seg.atom_dump], z0=scene.bed_top, dt=scene.dt,
                                  bed_type=BED_TYPE, d=scene.d,
                                  density=scene.material.density)
        parts.append(ts)
        done.add(seg.index)
    if not parts:
        raise ValueError(f"no finished segment in {run_dir}")
    ts = xr.concat(parts, dim="time", combine_attrs="override") if len(parts) > 1 else parts[0]
    ts = ts.drop_duplicates("time")
    if new:
        ts.attrs["segments"] = json.dumps(sorted(done))
        provenance.write_dataset(ts, path)
    return ts


@dataclass
class SteadyController:
    """Continue while transient; average once steady; give up at ``timing.max_time``."""

    criteria: SteadyCriteria = field(default_factory=SteadyCriteria)

    def after_segment(self, scene: Scene, run_dir: Path, state: RunState) -> Action:
        if state.averaging_since is not None:
            return _averaging_action(scene, state)
        ts = run_time_series(scene, run_dir, state)
        ts = ts.sel(time=slice(state.t_settled + 1e-12, None))  # the flow after tilting
        t_flow = state.t_now - state.t_settled
        verdict = steady.assess(ts, **self.criteria.assess_kwargs(scene.d))
        state.verdict = {"steady": bool(verdict.steady), "flowing": bool(verdict.flowing),
                         "reason": str(verdict.reason), "t": state.t_now}
        if verdict.steady and t_flow >= self.criteria.min_flow_time:
            return "average"
        seg = scene.steps(scene.timing.segment_time) * scene.dt
        if t_flow + seg > scene.timing.max_time * (1 + 1e-9):
            state.verdict["reason"] = (f"not steady at the time limit "
                                       f"{scene.timing.max_time:g} s: {verdict.reason}")
            return "give_up"
        return "continue"


def controller_for(scene: Scene, criteria: Mapping[str, Any] | None = None) -> SteadyController:
    """The production controller of ``scene`` with the config's steady-state criteria."""
    return SteadyController(SteadyCriteria(**(criteria or {})))


def reduce_run(manifest_path: str | Path, out_path: str | Path, *, bin_width_over_d: float,
               config_subset: Mapping[str, Any] | None = None) -> xr.Dataset:
    """Depth profiles of a finished run, averaged over its averaging segments.

    A run that gave up unsteady is averaged over its last ``timing.average_time`` and
    carries ``steady = 0`` in its attributes; it is never passed off as steady. A dump
    holding NaN or inf raises :class:`BrokenRunError` and nothing is written.
    """
    manifest_path = Path(manifest_path)
    run_dir = manifest_path.parent
    manifest = json.loads(manifest_path.read_text())
    scene = Scene.from_dict(manifest["scene"])
    segments = manifest["segments"]
    chosen = [s for s in segments if s["index"] in manifest["average_segments"]]
    if not chosen:  # gave up: the last average_time of the run, marked unsteady
        n = max(1, math.ceil(scene.timing.average_time / scene.timing.segment_time - 1e-9))
        chosen = segments[-n:]
    for seg in segments:  # the time series reads every segment, the profiles the chosen
        log_file = _segment_log(run_dir, seg["atom_dump"])
        check_finite(run_dir / seg["atom_dump"], log_file)
        if seg in chosen:
            check_finite(run_dir / seg["contact_dump"], log_file)
    ds = profiles.depth_profiles(
        [run_dir / s["atom_dump"] for s in chosen],
        [run_dir / s["contact_dump"] for s in chosen],
        z0=scene.bed_top, bin_width=bin_width_over_d * scene.d,
        density=scene.material.density, dt=scene.dt, d=scene.d, bed_type=BED_TYPE,
        n_bed=int(manifest["n_bed"]), bed_diameter=scene.bed_diameter,
        steps_per_period=scene.steps_per_period,
        samples_per_period=scene.timing.samples_per_period, time_series=False)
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
