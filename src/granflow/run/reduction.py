"""Glue between a run directory and the science modules.

* :class:`SteadyController` decides, after every segment, from the run's time series
  (``profiles.time_series`` of each segment, kept beside it as ``segNNNN.ts.nc``, so that it
  outlives the segment's pruned dumps and dies with a segment that is redone) and the steady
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
from typing import Any, Callable, Mapping

import numpy as np
import xarray as xr

from granflow.core import provenance
from granflow.engine.dump import is_binary, iter_snapshots
from granflow.engine.liggghts_input import BED_TYPE
from granflow.model.bed import bed_count
from granflow.model.scene import BEADS_PER_D3, G, Scene
from granflow.reduce import profiles
from granflow.run import hstop, steady
from granflow.run.simulate import Action, RunState, atomic_write_text, averaging_action, simulate


class BrokenRunError(RuntimeError):
    """A run's output cannot be trusted (NaN or inf in a dump); the message names the file."""


_NOT_FINITE = re.compile(rb"nan|inf", re.IGNORECASE)


def check_finite(path: str | Path, log_file: str | Path | None = None) -> None:
    """Raise :class:`BrokenRunError` if the dump ``path`` holds a NaN or an inf.

    The dump readers would average such a value away (or into every bin); a broken
    simulation must never become a plausible profile. A byte scan of a text dump, a check of
    every value of a binary one.
    """
    path = Path(path)
    if path.stat().st_size == 0:
        return
    where = f"; see {log_file}" if log_file else ""
    if is_binary(path):
        for snap in iter_snapshots([path]):
            for name, col in snap.columns.items():
                bad = np.flatnonzero(~np.isfinite(col))
                if bad.size:
                    raise BrokenRunError(
                        f"non-finite value in {path}: {name} = {float(col[bad[0]])!r} of atom row "
                        f"{bad[0] + 1} at timestep {snap.timestep}: the simulation blew "
                        f"up{where}")
        return
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mm:
        m = _NOT_FINITE.search(mm)
        if m is None:
            return
        line_no = mm[:m.start()].count(b"\n") + 1
        start = mm.rfind(b"\n", 0, m.start()) + 1
        end = mm.find(b"\n", m.end())
        line = mm[start:end if end >= 0 else len(mm)].decode(errors="replace").strip()
    raise BrokenRunError(f"non-finite value in {path} line {line_no} ({line[:120]!r}): "
                         f"the simulation blew up{where}")


def _segment_log(run_dir: Path, atom_dump: str) -> Path:
    return run_dir / (Path(atom_dump).stem + ".log")


@dataclass(frozen=True)
class SteadyCriteria:
    """Steady-state tolerances (see :mod:`granflow.run.steady`), from the config's ``steady``."""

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
    """Time series of the run's finished segments, each computed once from its atom dump and
    kept as ``segNNNN.ts.nc`` beside it (:func:`granflow.run.simulate.prune_dumps` keeps it)."""
    parts: list[xr.Dataset] = []
    for seg in state.segments:
        path = run_dir / f"seg{seg.index:04d}.ts.nc"
        if path.exists():
            with xr.open_dataset(path) as cached:
                parts.append(cached.load())
            continue
        check_finite(run_dir / seg.atom_dump, _segment_log(run_dir, seg.atom_dump))
        ts = profiles.time_series([run_dir / seg.atom_dump], z0=scene.bed_top, dt=scene.dt,
                                  bed_type=BED_TYPE, d=scene.d,
                                  density=scene.material.density)
        provenance.write_dataset(ts, path)
        parts.append(ts)
    if not parts:
        raise ValueError(f"no finished segment in {run_dir}")
    ts = xr.concat(parts, dim="time", combine_attrs="override") if len(parts) > 1 else parts[0]
    return ts.drop_duplicates("time")


@dataclass
class SteadyController:
    """Continue while transient; average once steady; give up at ``timing.max_time``."""

    criteria: SteadyCriteria = field(default_factory=SteadyCriteria)

    def after_segment(self, scene: Scene, run_dir: Path, state: RunState) -> Action:
        if state.averaging_since is not None:
            return averaging_action(scene, state)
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
    chosen = [s for s in segments if s["index"] in manifest["reduced_segments"]]
    for seg in chosen:  # the time series of every segment was checked when it was made
        log_file = _segment_log(run_dir, seg["atom_dump"])
        check_finite(run_dir / seg["atom_dump"], log_file)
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


# ---- h_stop probes ------------------------------------------------------------------------
@dataclass
class ProbeController:
    """Run an h_stop probe until it is classified flowing or arrested (granflow.run.hstop).

    ``probe_time`` (s of flow) is the cap: a probe still undecided there ends with
    ``verdict["decided"] = False`` and moves neither end of the bracket (hstop's rule).
    """

    threshold: float = 0.01
    window: float = 0.5
    probe_time: float = 3.0

    def after_segment(self, scene: Scene, run_dir: Path, state: RunState) -> Action:
        ts = run_time_series(scene, run_dir, state)
        t0 = state.t_settled if state.segments and state.t_settled > 0 else None
        if t0 is not None:
            ts = ts.sel(time=slice(t0 + 1e-12, None))
        verdict = hstop.classify_probe(ts, d=scene.d, threshold=self.threshold,
                                       window=self.window)
        state.verdict = {"steady": bool(verdict.decided), "flowing": bool(verdict.flowing),
                         "decided": bool(verdict.decided), "reason": verdict.reason,
                         "mean_vx_over_sqrt_gd": verdict.mean_vx_over_sqrt_gd}
        if verdict.decided:
            return "done"
        t_flow = state.t_now - state.t_settled
        seg = scene.steps(scene.timing.segment_time) * scene.dt
        if t_flow + seg > self.probe_time * (1 + 1e-9):
            state.verdict["reason"] = (f"undecided at the probe time limit {self.probe_time:g} s"
                                       f" ({verdict.reason}): moves no end of the bracket")
            state.verdict["flowing"] = False
            return "done"
        return "continue"


def _last_segment(run_dir: Path) -> tuple[Path, Path]:
    """(restart, atom dump) of the last finished segment of a run."""
    state = RunState.load(run_dir / "state.json")
    if not state.segments:
        raise ValueError(f"{run_dir} has no finished segment to start a probe from")
    last = state.segments[-1]
    return run_dir / f"seg{last.index:04d}.restart", run_dir / last.atom_dump


def cut_height(atom_dump: Path, n_keep: int) -> float:
    """Height (m) below which exactly the ``n_keep`` lowest flowing beads of the last snapshot lie."""
    snap = None
    for snap in iter_snapshots([atom_dump]):
        pass
    if snap is None:
        raise ValueError(f"{atom_dump} holds no snapshot")
    z = np.sort(snap["z"][snap["type"] != BED_TYPE])
    if not 0 < n_keep < z.size:
        raise ValueError(f"cannot keep {n_keep} of the {z.size} beads of {atom_dump}")
    return float(0.5 * (z[n_keep - 1] + z[n_keep]))


def _probe_height_over_d(scene: Scene, run_dir: Path, window: float) -> float:
    ts = run_time_series(scene, run_dir, RunState.load(run_dir / "state.json"))
    t_end = float(ts["time"].values[-1])
    h = ts["free_surface"].sel(time=slice(t_end - window, None))
    # a free surface at (or, by the half-bin of the profile, just below) the bed top means
    # that no bead lies above the bed: a deposit of height 0
    return max(float(h.mean()) / scene.d, 0.0)


def hstop_step(previous: str | Path | None, output: str | Path, *, scene_params: Mapping,
               n_min: int, n_max: int, probe_root: str | Path, threshold: float,
               window: float, probe_time: float, tolerance_over_d: float,
               mpi_ranks: int = 1, log: Callable[[str], None] = print) -> dict[str, Any]:
    """One iteration of the h_stop bisection: run the next probe, update the bracket.

    The first probe settles and tilts a fresh pile of ``n_max`` beads; every later probe
    starts from the last restart of the smallest flowing probe so far, with its top beads
    deleted down to N (the paper's "reducing h back down").
    """
    probe_root = Path(probe_root)
    if previous is None:
        n_min = lowest_probe_n(scene_params, n_min, n_max, probe_root)
        if n_min >= n_max:
            raise hstop.BracketError(
                f"the lowest probe ({n_min} beads: hstop.h_min_over_d above the layer that "
                f"fills the bed gaps) is not below the starting probe ({n_max} beads, "
                "hstop.h_max_over_d): raise h_max_over_d")
        bracket, record = hstop.start(n_max=n_max, n_min=n_min), {"probes": []}
    else:
        record = json.loads(Path(previous).read_text())
        bracket = hstop.from_json(json.dumps(record["bracket"]))
    n = hstop.next_probe_n(bracket)
    scene = Scene.from_dict({**scene_params, "n_particles": n, "mpi_ranks": mpi_ranks})
    controller = ProbeController(threshold=threshold, window=window, probe_time=probe_time)
    run_dir = probe_root / f"probe~{n}"
    restart_from = delete_above = None
    if bracket.n_flow is not None:
        source = probe_root / f"probe~{bracket.n_flow}"
        restart_from, dump = _last_segment(source)
        delete_above = cut_height(dump, n)
        log(f"probe N = {n}: from {source.name}, deleting beads above z = {delete_above:.4g} m")
    else:
        log(f"probe N = {n}: a fresh pile (the flowing start of the bracket)")
    manifest = simulate(scene, run_dir, controller=controller, scene_name=f"hstop {run_dir}",
                        log=log, restart_from=restart_from, delete_above=delete_above,
                        reduced=False)
    decided = bool(manifest["verdict"].get("decided", True))
    flowing = bool(manifest["verdict"]["flowing"]) and decided
    h = _probe_height_over_d(scene, run_dir, window)
    bracket = hstop.update(bracket, n, h, flowing, decided=decided)
    probe = {"n": n, "h_over_d": h, "flowing": flowing, "decided": decided,
             "reason": manifest["verdict"]["reason"],
             "simulated_time": manifest["simulated_time"],
             "wall_seconds": manifest["wall_seconds"], "run": str(run_dir)}
    word = ("flowing" if flowing else "arrested") if decided else "undecided"
    log(f"probe N = {n}: h = {h:.2f} d, {word} ({probe['reason']})")
    out = {"bracket": json.loads(hstop.to_json(bracket)), "probes": record["probes"] + [probe],
           "status": hstop.status(bracket, tolerance_over_d)}
    atomic_write_text(output, json.dumps(out, indent=1))
    return out


def lowest_probe_n(scene_params: Mapping, n_min: int, n_max: int,
                   probe_root: str | Path) -> int:
    """Bead count of the lowest h_stop probe on the case's bed (:func:`hstop.min_probe_n`).

    ``n_min`` (the config's ``hstop.h_min_over_d`` on the base) is taken as the height wanted
    above the layer that fills the bed gaps. The bed is the one the case builds: its achieved
    coverage from ``bed.json`` of the starting probe when it exists, else from the same
    sphere count :func:`granflow.model.bed.bed_count` gives.
    """

    scene = Scene.from_dict({**scene_params, "n_particles": n_max, "mpi_ranks": 1})
    info = Path(probe_root) / f"probe~{n_max}" / "bed.json"
    coverage = math.nan
    if info.exists():
        coverage = float(json.loads(info.read_text()).get("bed_coverage", math.nan))
    if not math.isfinite(coverage):
        n_bed = bed_count(scene.lx, scene.ly, scene.bed_diameter, scene.bed.coverage)
        coverage = n_bed * math.pi * scene.bed_diameter ** 2 / 4 / (scene.lx * scene.ly)
    per_d = BEADS_PER_D3 * scene.box.area_d2()
    return hstop.min_probe_n(n_min / per_d, scene.bed.lambda_over_d, coverage, per_d)


def hstop_summary(step_json: str | Path, *, theta: float, gamma: float, lambda_over_d: float,
                  tolerance_over_d: float) -> dict[str, Any]:
    """The h_stop of a finished chain: value +- half width, or a bound, and its cost."""
    record = json.loads(Path(step_json).read_text())
    bracket = hstop.from_json(json.dumps(record["bracket"]))
    status = hstop.status(bracket, tolerance_over_d)
    res = hstop.result(bracket)
    return {"theta": theta, "gamma": gamma, "lambda_over_d": lambda_over_d,
            "status": status, "kind": res.kind, "h_stop_over_d": res.h_stop,
            "half_width_over_d": res.half_width, "n_probes": len(record["probes"]),
            "n_undecided": res.n_undecided,
            "simulated_time": sum(p["simulated_time"] for p in record["probes"]),
            "wall_seconds": sum(p["wall_seconds"] for p in record["probes"]),
            "probes": record["probes"]}


def collect_hstop(summaries: list[Mapping[str, Any]], d: float) -> xr.Dataset:
    """The h_stop dataset: one ``case`` per (theta, Gamma, d/lambda)."""
    def col(key: str) -> np.ndarray:
        return np.array([s[key] for s in summaries])

    h = np.array([np.nan if s["h_stop_over_d"] is None else s["h_stop_over_d"]
                  for s in summaries], dtype=float)
    hw = np.array([np.nan if s["half_width_over_d"] is None else s["half_width_over_d"]
                   for s in summaries], dtype=float)
    ds = xr.Dataset(
        {"h_stop": ("case", h * d, {"units": "m", "long_name": "deposit height h_stop"}),
         "h_stop_over_d": ("case", h, {"units": "1", "long_name": "h_stop / d"}),
         "half_width_over_d": ("case", hw, {"units": "1",
                                            "long_name": "half width of the final bracket / d"}),
         "kind": ("case", col("kind").astype(str), {"units": "1", "long_name":
                  "value, upper_bound (flows at the smallest h, or every smaller probe "
                  "undecided), lower_bound (arrests at the largest h) or undecided (the "
                  "starting probe undecided)"}),
         "n_probes": ("case", col("n_probes").astype(int), {"units": "1",
                      "long_name": "probes run"}),
         "n_undecided": ("case", np.array([int(s.get("n_undecided", 0)) for s in summaries],
                                          dtype=int),
                         {"units": "1", "long_name": "probes still undecided at probe_time "
                          "(they moved no end of the bracket)"}),
         "simulated_time": ("case", col("simulated_time").astype(float),
                            {"units": "s", "long_name": "simulated time of all probes"}),
         "wall_seconds": ("case", col("wall_seconds").astype(float),
                          {"units": "s", "long_name": "wall time of all probes"})},
        coords={"theta": ("case", col("theta").astype(float), {"units": "degree"}),
                "gamma": ("case", col("gamma").astype(float), {"units": "1"}),
                "lambda_over_d": ("case", col("lambda_over_d").astype(float), {"units": "1"})})
    return ds
