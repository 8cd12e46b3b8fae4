"""The h_stop chain: run the probes of :mod:`granflow.run.hstop_search` (paper Sec. 3.1, Eq. 1).

"Keeping the angle constant, and gradually decreasing the height h": a flowing state is
thinned by deleting its top beads down to N, run at (theta, Gamma) and classified
(:func:`granflow.run.hstop_search.sequential_verdict`); h is the free surface (half-bulk solid
fraction) above the bed top, averaged over the probe's last window. One probe per Snakemake
checkpoint step (:func:`hstop_step`), its record written to one JSON file; :func:`hstop_summary`
and :func:`collect_hstop` once the chain is over.

Contract of a step file: ``bracket`` (:func:`to_json`), ``probes`` (one record per probe:
``n``, ``h_over_d``, ``flowing``, ``decided``, ``reason``, ``simulated_time``,
``wall_seconds``, ``cpu_seconds`` of its LIGGGHTS runs, ``run``, ``source``), ``status``, and
``plan`` / ``guess`` (where the chain probes before it bisects, and which neighbour that came
from; absent in the step files of the plain bisection).

Warm start: a probe thins the smallest flowing probe of its own chain; before one exists, the
smallest flowing probe at least as large of a chain at the same theta (another Gamma;
:func:`find_source`); only without either is a pile launched (settled, run at
``timing.launch_theta``, tilted to theta). Lowest probe: :func:`min_probe_n` puts it
``h_min_over_d`` above the layer that fills the bed gaps (:func:`gap_fill_height_over_d`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import xarray as xr

from granflow.model.bed import bed_count, coverage_of
from granflow.model.scene import BEADS_PER_D3, Scene
from granflow.run.chain_run import children_cpu_seconds, cut_height, write_step
from granflow.run.chain_run import last_step as chain_last_step
from granflow.run.hstop_search import (
    Bracket, BracketError, Neighbour, Plan, _from_dict, guess_from, next_n, plain_plan,
    plan_for, result, search_status, sequential_verdict, start, status, to_json, update)
from granflow.run.rundir import RunState, last_segment, probe_height_over_d, run_time_series
from granflow.run.simulate import Action, simulate

#: how far in theta (deg) a neighbouring chain's flowing probe may serve as a warm start: 0,
#: the same theta only. A state flowing at 24 deg thinned to 8.25d flowed at 22 deg, where
#: the default run's 11.06d probe thinned from a 22 deg flow arrested: a steeper flow brings
#: its momentum along, and h_stop is defined at a constant angle
SOURCE_THETA_RANGE = 0.0
#: the first step (in d) by which a search leaves a side of its guess that did not confirm
GALLOP_STEP_OVER_D = 1.0
#: the guess's half width as a fraction of hstop.tolerance_over_d: both sides confirmed is
#: a converged bracket
GUESS_HALF_WIDTH = 0.8


def read_step(path: str | Path) -> tuple[dict[str, Any], Bracket]:
    """A chain step's record (the JSON :func:`hstop_step` writes) and its bracket."""
    record = json.loads(Path(path).read_text())
    return record, _from_dict(record["bracket"])


# ---- the lowest probe ---------------------------------------------------------------------
def gap_fill_height_over_d(lambda_over_d: float, coverage: float) -> float:
    """Height (in d) of bulk-packed beads holding the free volume between the bed spheres.

    The bed: spheres of diameter lambda resting on z = 0 (top at z = lambda) covering the
    area fraction ``coverage`` (projected discs). The free volume below the bed top per unit
    area is lambda - coverage * (2/3) lambda (a sphere fills 2/3 of its circumscribed
    cylinder); filled at the bulk packing of the pile, it holds as many beads as a layer of
    that height above the bed top.

    Parameters
    ----------
    lambda_over_d : float
        Bed-sphere diameter lambda/d.
    coverage : float
        Achieved area coverage of the bed (``RoughBed.coverage``, ``bed.json``).

    Returns
    -------
    float
        lambda/d (1 - 2 coverage / 3).
    """
    if not lambda_over_d > 0:
        raise ValueError(f"lambda_over_d = {lambda_over_d!r} must be > 0")
    if not 0 <= coverage < 1:
        raise ValueError(f"coverage = {coverage!r} must be in [0, 1)")
    return float(lambda_over_d * (1.0 - 2.0 * coverage / 3.0))


def min_probe_n(h_min_over_d: float, lambda_over_d: float, coverage: float,
                beads_per_height_d: float) -> int:
    """Bead count of the lowest probe: the gap-filling beads plus ``h_min_over_d`` above them.

    Parameters
    ----------
    h_min_over_d : float
        Smallest probed height above the filled bed, h/d.
    lambda_over_d, coverage : float
        The bed (see :func:`gap_fill_height_over_d`).
    beads_per_height_d : float
        Beads per unit of h/d on the base (``BEADS_PER_D3`` x base area in d^2).

    Returns
    -------
    int
    """
    fill = gap_fill_height_over_d(lambda_over_d, coverage)
    return int(math.ceil(beads_per_height_d * (fill + h_min_over_d)))


# ---- the chain: one probe per step --------------------------------------------------------
@dataclass
class ProbeController:
    """Run an h_stop probe until it is flowing or arrested (:func:`sequential_verdict`).

    ``probe_time`` (s of flow) is the cap: a probe still undecided there ends with
    ``verdict["decided"] = False`` and moves neither end of the bracket.
    """

    threshold: float
    window: float
    probe_time: float

    def after_segment(self, scene: Scene, run_dir: Path, state: RunState) -> Action:
        ts = run_time_series(scene, run_dir, state)
        t0 = state.t_settled if state.segments and state.t_settled > 0 else None
        if t0 is not None:
            ts = ts.sel(time=slice(t0 + 1e-12, None))
        verdict = sequential_verdict(ts, d=scene.d, threshold=self.threshold, window=self.window)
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


def probe_dir(probe_root: str | Path, n: int) -> Path:
    """The run directory of the chain's probe of ``n`` beads."""
    return Path(probe_root) / f"probe~{n}"


def hstop_step(previous: str | Path | None, output: str | Path, *, scene_params: Mapping,
               n_min: int, n_max: int, probe_root: str | Path, threshold: float,
               window: float, probe_time: float, tolerance_over_d: float,
               mpi_ranks: int = 1, neighbours: Sequence[Mapping[str, Any]] = (),
               log: Callable[[str], None] = print) -> dict[str, Any]:
    """One step of the h_stop search: run the next probe of the plan, update the bracket.

    ``neighbours``: the other chains of the study on the same bed (``theta``, ``gamma``,
    ``root``: their step directories). Step 0 takes its guess from those finished and keeps it
    in its record (:func:`first_record`); every probe starts warm where it can
    (:func:`warm_start`). Returns the step's record, also written to ``output``.
    """
    probe_root = Path(probe_root)
    if previous is None:
        record, bracket = first_record(scene_params, n_min, n_max, probe_root, neighbours,
                                       tolerance_over_d, log)
    else:
        record, bracket = read_step(previous)
    plan = Plan(**record["plan"]) if "plan" in record else plain_plan(bracket.n_min,
                                                                     bracket.n_max)
    n = next_n(bracket, plan)
    if n is None:
        raise BracketError(f"the search in {probe_root} is over "
                           f"({status(bracket, tolerance_over_d)}): no probe left to run")
    scene = Scene.from_dict({**scene_params, "n_particles": n, "mpi_ranks": mpi_ranks})
    run_dir = probe_dir(probe_root, n)
    restart_from, delete_above, source = warm_start(bracket, n, probe_root, scene, neighbours,
                                                    log)
    cpu_before = children_cpu_seconds()
    manifest = simulate(scene, run_dir, scene_name=f"hstop {run_dir}", log=log,
                        controller=ProbeController(threshold=threshold, window=window,
                                                   probe_time=probe_time),
                        restart_from=restart_from, delete_above=delete_above, reduced=False)
    decided = bool(manifest["verdict"].get("decided", True))
    flowing = bool(manifest["verdict"]["flowing"]) and decided
    h = probe_height_over_d(scene, run_dir, window)
    bracket = update(bracket, n, h, flowing, decided=decided)
    probe = {"n": n, "h_over_d": h, "flowing": flowing, "decided": decided,
             "reason": manifest["verdict"]["reason"],
             "simulated_time": manifest["simulated_time"],
             "wall_seconds": manifest["wall_seconds"], "run": str(run_dir), "source": source,
             "cpu_seconds": children_cpu_seconds() - cpu_before}
    word = ("flowing" if flowing else "arrested") if decided else "undecided"
    log(f"probe N = {n}: h = {h:.2f} d, {word} ({probe['reason']})")
    out = {**record, "bracket": json.loads(to_json(bracket)),
           "probes": record["probes"] + [probe],
           "status": search_status(bracket, tolerance_over_d, plan)}
    write_step(output, out)
    return out


def first_record(scene_params: Mapping, n_min: int, n_max: int, probe_root: Path,
                 neighbours: Sequence[Mapping[str, Any]], tolerance_over_d: float,
                 log: Callable[[str], None]) -> tuple[dict[str, Any], Bracket]:
    """The empty record and bracket of a chain's step 0, with its plan: from the guess of
    the finished neighbours (:func:`granflow.run.hstop_search.guess_from`), if any."""
    n_min = lowest_probe_n(scene_params, n_min, n_max, probe_root)
    if n_min >= n_max:
        raise BracketError(
            f"the lowest probe ({n_min} beads: hstop.h_min_over_d above the layer that "
            f"fills the bed gaps) is not below the starting probe ({n_max} beads, "
            "hstop.h_max_over_d): raise h_max_over_d")
    theta, gamma = _case_of(scene_params, n_max)
    known = [_neighbour(nb) for nb in neighbours]
    guess = guess_from(theta, gamma, [k for k in known if k is not None],
                       GUESS_HALF_WIDTH * tolerance_over_d)
    per_d, fill = bed_geometry(scene_params, n_max, probe_root)
    plan = plan_for(guess, n_min=n_min, n_max=n_max, beads_per_d=per_d, fill_over_d=fill,
                    step_over_d=GALLOP_STEP_OVER_D)
    log(f"plan: first N = {plan.first}, then {plan.low or n_min} "
        f"({'guess from ' + guess.source if guess else 'no finished neighbour: bisection'})")
    record = {"probes": [], "plan": plan.to_dict(),
              "guess": None if guess is None else {"h_high": guess.h_high,
                                                   "h_low": guess.h_low,
                                                   "source": guess.source}}
    return record, start(n_max=n_max, n_min=n_min)


def _case_of(scene_params: Mapping, n: int) -> tuple[float, float]:
    scene = Scene.from_dict({**scene_params, "n_particles": n, "mpi_ranks": 1})
    return float(scene.theta_deg), float(scene.vibration.gamma)


def last_step(root: str | Path) -> tuple[dict[str, Any], Bracket] | None:
    """The record and bracket of the last step written in a chain directory, or None."""
    path = chain_last_step(root)
    return read_step(path) if path is not None else None


def _neighbour(nb: Mapping[str, Any]) -> Neighbour | None:
    """What a neighbouring chain knows once it is finished (None before)."""
    last = last_step(nb["root"])
    if last is None or last[0]["status"] == "probing":
        return None
    bracket = last[1]
    return Neighbour(theta=float(nb["theta"]), gamma=float(nb["gamma"]),
                     kind=result(bracket).kind, h_flow=bracket.h_flow,
                     h_arrest=bracket.h_arrest)


def find_source(theta: float, gamma: float, n: int,
                neighbours: Sequence[Mapping[str, Any]]) -> Path | None:
    """The run directory of a neighbour's flowing probe to thin down to ``n`` beads: within
    :data:`SOURCE_THETA_RANGE` of theta (the nearest theta first), the smallest of at least
    ``n`` beads, then the nearest Gamma. None if there is none."""
    best: tuple[tuple[float, int, float], Path] | None = None
    for nb in neighbours:
        dtheta = abs(float(nb["theta"]) - theta)
        last = last_step(nb["root"]) if dtheta <= SOURCE_THETA_RANGE else None
        for p in (last[0]["probes"] if last else []):
            run_dir = probe_dir(nb["root"], p["n"])
            if not (p["flowing"] and p["decided"] and p["n"] >= n
                    and (run_dir / "state.json").exists()):
                continue
            key = (dtheta, int(p["n"]), abs(float(nb["gamma"]) - gamma))
            if best is None or key < best[0]:
                best = (key, run_dir)
    return None if best is None else best[1]


def warm_start(bracket: Bracket, n: int, probe_root: Path, scene: Scene,
               neighbours: Sequence[Mapping[str, Any]],
               log: Callable[[str], None]) -> tuple[Path | None, float | None, str]:
    """(restart, cut height, what it is) of the probe of ``n`` beads: the chain's smallest
    flowing probe, else a neighbour's (:func:`find_source`), else a launched pile."""
    source = (probe_dir(probe_root, bracket.n_flow) if bracket.n_flow is not None else
              find_source(scene.theta_deg, scene.vibration.gamma, n, neighbours))
    if source is None:
        log(f"probe N = {n}: a launched pile (no flowing state to thin)")
        return None, None, "launched"
    restart, dump = last_segment(source)
    n_source = int(source.name.split("~")[1])
    cut = cut_height(dump, n) if n < n_source else None
    log(f"probe N = {n}: from {source}" +
        (f", deleting beads above z = {cut:.4g} m" if cut is not None else ""))
    return restart, cut, str(source)


def bed_geometry(scene_params: Mapping, n_max: int,
                 probe_root: str | Path) -> tuple[float, float]:
    """:func:`scene_bed_geometry` of the case's scene, with the achieved coverage from
    ``bed.json`` of the starting probe when it exists."""
    scene = Scene.from_dict({**scene_params, "n_particles": n_max, "mpi_ranks": 1})
    return scene_bed_geometry(scene, probe_dir(probe_root, n_max) / "bed.json")


def scene_bed_geometry(scene: Scene, bed_info: Path | None = None) -> tuple[float, float]:
    """(beads per d of height on the base, the gap-filling layer's height in d) of a scene's
    bed: its achieved coverage from ``bed_info`` (a run's ``bed.json``) when that exists,
    else from the sphere count :func:`granflow.model.bed.bed_count` gives."""
    coverage = math.nan
    if bed_info is not None and bed_info.exists():
        coverage = float(json.loads(bed_info.read_text()).get("bed_coverage", math.nan))
    if not math.isfinite(coverage):
        n_bed = bed_count(scene.lx, scene.ly, scene.bed_diameter, scene.bed.coverage)
        coverage = coverage_of(n_bed, scene.bed_diameter, scene.lx, scene.ly)
    per_d = BEADS_PER_D3 * scene.box.area_d2()
    return per_d, gap_fill_height_over_d(scene.bed.lambda_over_d, coverage)


def lowest_of(per_d: float, fill_over_d: float, n_min: int) -> int:
    """Bead count of the lowest probe: ``n_min`` (the config's ``hstop.h_min_over_d`` on the
    base) as the height wanted above the layer that fills the bed gaps."""
    return int(math.ceil(per_d * (fill_over_d + n_min / per_d)))


def lowest_probe_n(scene_params: Mapping, n_min: int, n_max: int,
                   probe_root: str | Path) -> int:
    """:func:`lowest_of` on the case's bed (:func:`bed_geometry`)."""
    return lowest_of(*bed_geometry(scene_params, n_max, probe_root), n_min)


def hstop_summary(step_json: str | Path, *, theta: float, gamma: float, lambda_over_d: float,
                  tolerance_over_d: float) -> dict[str, Any]:
    """The h_stop of a finished chain: value +- half width, or a bound, and its cost."""
    record, bracket = read_step(step_json)
    res = result(bracket)
    return {"theta": theta, "gamma": gamma, "lambda_over_d": lambda_over_d,
            "status": record.get("status", status(bracket, tolerance_over_d)),
            "kind": res.kind, "h_stop_over_d": res.h_stop,
            "half_width_over_d": res.half_width, "n_probes": len(record["probes"]),
            "n_undecided": res.n_undecided,
            "simulated_time": sum(p["simulated_time"] for p in record["probes"]),
            "wall_seconds": sum(p["wall_seconds"] for p in record["probes"]),
            "cpu_seconds": sum(p.get("cpu_seconds", 0.0) for p in record["probes"]),
            "bead_seconds": sum(p["n"] * p["simulated_time"] for p in record["probes"]),
            "probes": record["probes"]}


def collect_hstop(summaries: list[Mapping[str, Any]], d: float) -> xr.Dataset:
    """The h_stop dataset: one ``case`` per (theta, Gamma, d/lambda, seed)."""
    def col(key: str) -> np.ndarray:
        return np.array([s[key] for s in summaries])

    def num(key: str) -> np.ndarray:  # None or absent (the other protocol's keys): NaN
        return np.array([np.nan if s.get(key) is None else s[key] for s in summaries],
                        dtype=float)

    h, hw = num("h_stop_over_d"), num("half_width_over_d")
    ds = xr.Dataset(
        {"h_stop": ("case", h * d, {"units": "m", "long_name": "deposit height h_stop "
                                    "(measured free surface above the bed top)"}),
         "h_stop_over_d": ("case", h, {"units": "1", "long_name": "h_stop / d, measured "
                                       "free surface above the bed top"}),
         "half_width_over_d": ("case", hw, {"units": "1",
                                            "long_name": "half width of the final bracket / d"}),
         "h_stop_nominal_over_d": ("case", num("h_stop_nominal_over_d"), {
             "units": "1", "long_name": "h_stop / d from N, the paper's N <-> H relation "
             "(counts the beads in the bed's gaps); NaN for the bisection protocol"}),
         "half_width_nominal_over_d": ("case", num("half_width_nominal_over_d"), {
             "units": "1", "long_name": "half width of the final bracket / d, N-based"}),
         "observation_time": ("case", num("observation_time"), {
             "units": "s", "long_name": "T_obs: flow time before a probe is called flowing "
             "(step_down; NaN for the bisection)"}),
         "step_over_d": ("case", num("step_over_d"), {
             "units": "1", "long_name": "the step cut from a flowing layer near h_stop / d "
             "(step_down; NaN for the bisection)"}),
         "bead_seconds": ("case", num("bead_seconds"), {
             "units": "s", "long_name": "sum over probes of beads x simulated time"}),
         "cpu_seconds": ("case", num("cpu_seconds"), {
             "units": "s", "long_name": "CPU time of the probes' LIGGGHTS runs"}),
         "protocol": ("case", np.array([str(s.get("protocol", "bisection"))
                                        for s in summaries], dtype=str),
                      {"long_name": "h_stop protocol: step_down (the paper's) or bisection"}),
         "kind": ("case", col("kind").astype(str), {"long_name":
                  "value, upper_bound (flows at the smallest h, or every smaller probe "
                  "undecided), lower_bound (arrests at the largest h), undecided (the "
                  "starting probe undecided) or no_entry (step_down: no pile launched at "
                  "theta flowed up to h_max_over_d)"}),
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
        coords={"theta": ("case", col("theta").astype(float),
                          {"units": "degree", "long_name": "tilt angle theta"}),
                "gamma": ("case", col("gamma").astype(float),
                          {"units": "1", "long_name": "relative acceleration Gamma"}),
                "lambda_over_d": ("case", col("lambda_over_d").astype(float),
                                  {"units": "1", "long_name": "bed sphere diameter / d"}),
                "seed": ("case", np.array([int(s.get("seed") or 1) for s in summaries]),
                         {"units": "1", "long_name": "realization: the seed of the bed and "
                          "the pile"})})
    return ds
