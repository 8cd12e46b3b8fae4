"""Bisection for the deposit height h_stop(theta, Gamma) (paper Section 3.1, Eq. 1).

"The deposits h_stop are determined by keeping the angle constant, and gradually decreasing
the height h, i.e. the system size N ... the height at which the system jams and flow ceases
upon reducing h": a flowing state is thinned by deleting its top beads down to N, run, and
classified flowing or arrested. This module is the pure state machine behind that search; the
Snakemake checkpoint chain runs one probe per iteration and writes the :class:`Bracket` to one
JSON file each time.

The search, on the bead count N (heights ``h`` are measured free-surface heights in units of d):

1. probe ``n_max`` (the config's starting, flowing N). If it arrests, h_stop lies above the
   range: the result is a lower bound, ``h_stop >= h_arrest(n_max)``.
2. probe ``n_min``. If it flows, h_stop lies below the range: the result is an upper bound,
   ``h_stop < h_flow(n_min)``.
3. bisect on N between the smallest flowing and the largest arrested N until the half width
   ``|h_flow - h_arrest| / 2 <= tol_over_d`` (or the two N are adjacent); the result is
   ``h_stop = (h_flow + h_arrest) / 2 +- |h_flow - h_arrest| / 2``.

Probe classification (:func:`classify_probe`): with ``m1``, ``m2`` the means of the bulk
``mean_vx`` over the previous and last window (batch-means error ``se``, see
:mod:`granflow.run.steady`) and ``v_c = threshold * sqrt(g d)``, a probe is

* arrested iff ``|m2| < v_c`` and ``|m2| - |m1| <= max(drift_tolerance |m2|, n_sigma se)``
  (below the threshold and not growing: surface beads may still rearrange, the bulk does not
  move);
* undecided (``decided = False``, ``flowing = True``) while it is above ``v_c`` but still
  decelerating by more than that allowance, or while the series is shorter than two windows;
* flowing otherwise.

A probe runs until it is decided, up to its time limit (``hstop.probe_time``); one still
undecided there is recorded as undecided (``Probe.decided = False``) and moves neither end of
the bracket: the search bisects the widest remaining gap between the known ends and the
undecided bead counts, and ends ``"stalled"`` when no gap is left (``result`` then gives the
bracket it has, with the undecided probes counted). An undecided starting probe (``n_max``)
ends the chain as ``"undecided"``.

Lowest probe: :func:`gap_fill_height_over_d` is the height of bulk-packed beads that would
fill the free volume between the bed spheres (diameter lambda, area coverage c, resting on
z = 0, top at z = lambda); :func:`min_probe_n` puts the smallest probe ``h_min_over_d`` above
that, so its beads do not all sink into the bed gaps. Every probe's h is measured the same
way: the free surface (half-bulk solid fraction, :func:`granflow.reduce.profiles.free_surface_height`)
above the bed top, averaged over the last ``window`` of the probe.

The chain (:func:`hstop_step`, one probe per Snakemake checkpoint step, its record written
to one JSON file; :func:`hstop_summary` and :func:`collect_hstop` once it is over) runs each
probe through :func:`granflow.run.simulate.simulate` with a :class:`ProbeController`.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Literal, Mapping

import numpy as np
import xarray as xr

from granflow.core.atomic import atomic_write_text
from granflow.engine.dump import iter_snapshots
from granflow.engine.liggghts_input import BED_TYPE
from granflow.model.bed import bed_count, coverage_of
from granflow.model.scene import BEADS_PER_D3, Scene
from granflow.reduce.scaling import velocity_scale
from granflow.run.simulate import Action, RunState, last_segment, run_time_series, simulate
from granflow.run.steady import MIN_SAMPLES, N_BATCHES, N_SIGMA, window_stats

#: the drift a probe's bulk velocity may show and still count as not growing, relative to its
#: last-window mean (a fixed parameter of the probe rule, not a config key)
PROBE_DRIFT_TOLERANCE = 0.02
#: the format tag of a bracket's JSON (data, not a module path: the step files of finished
#: chains carry it, so it stays what it was when the module was granflow.hstop)
JSON_FORMAT = "granflow.hstop.bracket/1"

Status = Literal["probing", "converged", "below_range", "above_range", "stalled",
                 "undecided"]


class BracketError(ValueError):
    """A probe or bracket inconsistent with the search; the message names the values."""


# ---- probe classification -----------------------------------------------------------------
@dataclass(frozen=True)
class ProbeVerdict:
    """Outcome of :func:`classify_probe`; velocities scaled by sqrt(g d)."""

    flowing: bool
    #: False while the probe is too short or still decelerating above the threshold
    decided: bool
    reason: str
    mean_vx_over_sqrt_gd: float = math.nan
    #: change of |mean_vx| between the last two windows, and what counts as growth
    growth_over_sqrt_gd: float = math.nan
    growth_allowed_over_sqrt_gd: float = math.nan
    threshold: float = math.nan


def classify_probe(ts: xr.Dataset, *, d: float, threshold: float, window: float,
                   drift_tolerance: float = PROBE_DRIFT_TOLERANCE, n_sigma: float = N_SIGMA,
                   n_batches: int = N_BATCHES, min_samples: int = MIN_SAMPLES) -> ProbeVerdict:
    """Classify an h_stop probe run as flowing or arrested (criterion in the module docstring).

    Parameters
    ----------
    ts
        The probe's time series (dimension ``time`` in s, variable ``mean_vx`` in m/s).
    d
        Bead diameter (m).
    threshold
        Arrest threshold on ``|mean_vx| / sqrt(g d)`` (``hstop.threshold``).
    window
        Length (s) of each of the two compared windows.
    drift_tolerance, n_sigma, n_batches, min_samples
        As in :func:`granflow.run.steady.assess`.

    Returns
    -------
    ProbeVerdict
    """
    if not d > 0:
        raise ValueError(f"d = {d!r} must be > 0 m")
    if not threshold > 0:
        raise ValueError(f"threshold = {threshold!r} must be > 0")
    if "mean_vx" not in ts:
        raise KeyError("time series lacks 'mean_vx', which classify_probe needs")
    scale = velocity_scale(d)
    stats = window_stats(ts["mean_vx"], window, n_batches=n_batches, min_samples=min_samples)
    if stats is None:
        return ProbeVerdict(flowing=True, decided=False, reason="too short", threshold=threshold)
    if not all(map(math.isfinite, (stats.mean_last, stats.mean_previous,
                                   stats.standard_error))):
        return ProbeVerdict(flowing=True, decided=False,
                            reason="non-finite values in the last two windows",
                            threshold=threshold)
    v = abs(stats.mean_last) / scale
    growth = (abs(stats.mean_last) - abs(stats.mean_previous)) / scale
    allowed = stats.allowed_drift(drift_tolerance, n_sigma) / scale
    numbers = dict(mean_vx_over_sqrt_gd=stats.mean_last / scale, growth_over_sqrt_gd=growth,
                   growth_allowed_over_sqrt_gd=allowed, threshold=threshold)
    if v < threshold and growth <= allowed:
        return ProbeVerdict(flowing=False, decided=True,
                            reason=f"arrested: |mean_vx|/sqrt(gd) = {v:.3g} < {threshold:g} "
                                   "and not growing", **numbers)
    if v >= threshold and -growth > allowed:
        return ProbeVerdict(flowing=True, decided=False,
                            reason=f"decelerating: |mean_vx|/sqrt(gd) = {v:.3g} fell by "
                                   f"{-growth:.3g} over one window", **numbers)
    why = "growing" if v < threshold else f"|mean_vx|/sqrt(gd) = {v:.3g} >= {threshold:g}"
    return ProbeVerdict(flowing=True, decided=True, reason=f"flowing: {why}", **numbers)


# ---- bracket state ------------------------------------------------------------------------
@dataclass(frozen=True)
class Probe:
    """One finished probe: bead count, measured free-surface height h/d, outcome.

    ``decided = False``: still undecided at the probe's time limit; ``flowing`` is then
    meaningless and the probe moves neither end of the bracket.
    """

    n: int
    h: float
    flowing: bool
    decided: bool = True


@dataclass(frozen=True)
class Bracket:
    """State of the h_stop search at one (theta, Gamma).

    ``n_flow``/``h_flow``: the smallest N seen flowing and its height h/d; ``n_arrest``/
    ``h_arrest``: the largest N seen arrested and its h/d; None until observed. ``n_min`` and
    ``n_max`` bound the search (default: the bracket's own ends). ``history`` lists every probe.
    """

    h_flow: float | None = None
    n_flow: int | None = None
    h_arrest: float | None = None
    n_arrest: int | None = None
    n_min: int | None = None
    n_max: int | None = None
    history: tuple[Probe, ...] = field(default=())

    def __post_init__(self) -> None:
        n_min = self.n_min if self.n_min is not None else self.n_arrest
        n_max = self.n_max if self.n_max is not None else self.n_flow
        if n_min is None or n_max is None:
            raise BracketError(f"bracket needs n_min and n_max (or n_arrest and n_flow); got "
                               f"n_min = {self.n_min!r}, n_max = {self.n_max!r}")
        object.__setattr__(self, "n_min", int(n_min))
        object.__setattr__(self, "n_max", int(n_max))
        object.__setattr__(self, "history", tuple(self.history))
        if not 1 <= self.n_min < self.n_max:
            raise BracketError(f"need 1 <= n_min < n_max; got n_min = {self.n_min}, "
                               f"n_max = {self.n_max}")
        for n_key, h_key in (("n_flow", "h_flow"), ("n_arrest", "h_arrest")):
            n, h = getattr(self, n_key), getattr(self, h_key)
            if (n is None) != (h is None):
                raise BracketError(f"{n_key} = {n!r} and {h_key} = {h!r}: give both or neither")
            if n is not None and not self.n_min <= n <= self.n_max:
                raise BracketError(f"{n_key} = {n} outside [n_min, n_max] = "
                                   f"[{self.n_min}, {self.n_max}]")
        if (self.n_flow is not None and self.n_arrest is not None
                and not self.n_arrest < self.n_flow):
            raise BracketError(f"n_arrest = {self.n_arrest} must be < n_flow = {self.n_flow}")

    @property
    def complete(self) -> bool:
        """Both a flowing and an arrested probe are known."""
        return self.n_flow is not None and self.n_arrest is not None

    @property
    def undecided(self) -> tuple[int, ...]:
        """Bead counts of the probes still undecided at their time limit (sorted)."""
        return tuple(sorted({p.n for p in self.history if not p.decided}))

    def probed(self, n: int) -> bool:
        """Whether a probe at ``n`` beads has been run."""
        return any(p.n == n for p in self.history)


def start(n_max: int, n_min: int) -> Bracket:
    """Empty bracket over ``[n_min, n_max]``; ``n_max`` is the starting (flowing) N."""
    return Bracket(n_min=n_min, n_max=n_max)


def status(bracket: Bracket, tol_over_d: float) -> Status:
    """``'above_range'``, ``'below_range'``, ``'converged'``, ``'undecided'`` (the starting
    probe ``n_max`` was undecided), ``'stalled'`` (no bead count left to probe between the
    bracket's ends and the undecided probes), or ``'probing'``."""
    if bracket.n_flow is None and bracket.n_arrest is not None and \
            bracket.n_arrest == bracket.n_max:
        return "above_range"
    if bracket.n_arrest is None and bracket.n_flow is not None and \
            bracket.n_flow == bracket.n_min:
        return "below_range"
    if converged(bracket, tol_over_d):
        return "converged"
    if bracket.n_max in bracket.undecided:
        return "undecided"
    if _next(bracket) is None:
        return "stalled"
    return "probing"


def _next(bracket: Bracket) -> int | None:
    """The next bead count to probe, or None when nothing is left (see next_probe_n)."""
    if bracket.n_flow is None and bracket.n_arrest is None:
        return None if bracket.probed(bracket.n_max) else bracket.n_max
    if bracket.n_flow is None:
        return None  # n_max arrested, or arrested below an undecided n_max
    if bracket.n_arrest is None and not bracket.probed(bracket.n_min):
        return bracket.n_min
    lo = bracket.n_arrest if bracket.n_arrest is not None else bracket.n_min
    hi = bracket.n_flow
    points = [lo] + [n for n in bracket.undecided if lo < n < hi] + [hi]
    gaps = [(b - a, a, b) for a, b in zip(points[:-1], points[1:]) if b - a > 1]
    if not gaps:
        return None
    _, a, b = max(gaps)
    return (a + b) // 2


def converged(bracket: Bracket, tol_over_d: float) -> bool:
    """Whether h_stop is known to +- ``tol_over_d`` (or the flowing and arrested N touch)."""
    if not tol_over_d > 0:
        raise ValueError(f"tol_over_d = {tol_over_d!r} must be > 0")
    if not bracket.complete:
        return False
    return (abs(bracket.h_flow - bracket.h_arrest) / 2 <= tol_over_d
            or bracket.n_flow - bracket.n_arrest <= 1)


def next_probe_n(bracket: Bracket) -> int:
    """Bead count of the next probe: ``n_max``, then ``n_min``, then the bisection midpoint
    (with undecided probes in the bracket: the midpoint of the widest gap between the
    bracket's ends and the undecided bead counts).

    Raises :class:`BracketError` when the search is over (out of range, or adjacent N);
    check :func:`status` first.
    """
    if bracket.n_flow is None and bracket.n_arrest is None:
        if bracket.probed(bracket.n_max):
            raise BracketError(f"the starting probe n_max = {bracket.n_max} was undecided: "
                               "no flowing state to bisect from")
        return bracket.n_max
    if bracket.n_flow is None:
        if bracket.n_arrest == bracket.n_max:
            raise BracketError(f"n_max = {bracket.n_max} arrested: h_stop is above the range")
        return bracket.n_max
    if bracket.n_arrest is None:
        if bracket.n_flow == bracket.n_min:
            raise BracketError(f"n_min = {bracket.n_min} flows: h_stop is below the range")
        n = _next(bracket)
        if n is None:
            raise BracketError(f"no bead count left between n_min = {bracket.n_min} and "
                               f"n_flow = {bracket.n_flow} besides the undecided probes "
                               f"{list(bracket.undecided)}")
        return n
    if bracket.n_flow - bracket.n_arrest <= 1:
        raise BracketError(f"n_arrest = {bracket.n_arrest} and n_flow = {bracket.n_flow} are "
                           "adjacent: nothing left to bisect")
    n = _next(bracket)
    if n is None:
        raise BracketError(f"no bead count left between n_arrest = {bracket.n_arrest}, "
                           f"n_flow = {bracket.n_flow} and the undecided probes "
                           f"{list(bracket.undecided)}")
    return n


def update(bracket: Bracket, n: int, h_measured: float, flowing: bool,
           decided: bool = True) -> Bracket:
    """The bracket after a probe at ``n`` beads, measured height ``h_measured`` (units of d).

    An undecided probe (``decided=False``) is added to the history only: it moves neither
    ``n_flow`` nor ``n_arrest``.

    Raises :class:`BracketError` for a probe outside the open interval (n_arrest, n_flow)
    (inside [n_min, n_max]) — a repeated or contradictory probe.
    """
    n = int(n)
    h_measured = float(h_measured)
    if not math.isfinite(h_measured) or h_measured < 0:
        raise BracketError(f"h_measured = {h_measured!r} must be a finite height >= 0 (in d)")
    low = bracket.n_arrest if bracket.n_arrest is not None else bracket.n_min - 1
    high = bracket.n_flow if bracket.n_flow is not None else bracket.n_max + 1
    if not low < n < high:
        raise BracketError(f"probe at N = {n} outside the open interval ({low}, {high}) still "
                           "to be searched")
    if n in bracket.undecided:
        raise BracketError(f"probe at N = {n} repeats an undecided probe")
    history = bracket.history + (Probe(n=n, h=h_measured, flowing=bool(flowing) and decided,
                                       decided=bool(decided)),)
    if not decided:
        return dataclasses.replace(bracket, history=history)
    if flowing:
        return dataclasses.replace(bracket, n_flow=n, h_flow=h_measured, history=history)
    return dataclasses.replace(bracket, n_arrest=n, h_arrest=h_measured, history=history)


# ---- result -------------------------------------------------------------------------------
@dataclass(frozen=True)
class HStopResult:
    """h_stop/d from a bracket. ``kind``: ``'value'`` (h_stop +- half_width), ``'upper_bound'``
    (h_stop < h_stop field), ``'lower_bound'`` (h_stop >= field), or ``'pending'``."""

    kind: Literal["value", "upper_bound", "lower_bound", "pending", "undecided"]
    h_stop: float
    half_width: float
    n_probes: int
    #: probes still undecided at their time limit (they moved no end of the bracket)
    n_undecided: int = 0


def result(bracket: Bracket) -> HStopResult:
    """h_stop/d as midpoint +- half width, or the bound an out-of-range search gives.

    ``"undecided"``: the starting probe was undecided (no h_stop). A search whose smaller
    probes were all undecided gives the bound it has, ``h_stop < h_flow`` (``"upper_bound"``);
    the undecided probes are counted in ``n_undecided``.
    """
    n_probes, n_und = len(bracket.history), len(bracket.undecided)
    if bracket.complete:
        return HStopResult("value", (bracket.h_flow + bracket.h_arrest) / 2,
                           abs(bracket.h_flow - bracket.h_arrest) / 2, n_probes, n_und)
    if bracket.n_arrest is not None and bracket.n_arrest == bracket.n_max:
        return HStopResult("lower_bound", bracket.h_arrest, math.nan, n_probes, n_und)
    if bracket.n_flow is not None and bracket.n_flow == bracket.n_min:
        return HStopResult("upper_bound", bracket.h_flow, math.nan, n_probes, n_und)
    if bracket.n_max in bracket.undecided:
        return HStopResult("undecided", math.nan, math.nan, n_probes, n_und)
    if bracket.n_flow is not None and _next(bracket) is None:
        return HStopResult("upper_bound", bracket.h_flow, math.nan, n_probes, n_und)
    return HStopResult("pending", math.nan, math.nan, n_probes, n_und)


# ---- JSON ---------------------------------------------------------------------------------
def to_json(bracket: Bracket) -> str:
    """The bracket as a JSON document (with its probe history)."""
    data = dataclasses.asdict(bracket)
    data["history"] = [dataclasses.asdict(p) for p in bracket.history]
    return json.dumps({"format": JSON_FORMAT, **data}, indent=1, sort_keys=True)


def from_json(text: str) -> Bracket:
    """Inverse of :func:`to_json`."""
    return _from_dict(json.loads(text))


def read_step(path: str | Path) -> tuple[dict[str, Any], Bracket]:
    """A chain step's record (the JSON :func:`hstop_step` writes) and its bracket."""
    record = json.loads(Path(path).read_text())
    return record, _from_dict(record["bracket"])


def _from_dict(data: Mapping[str, Any]) -> Bracket:
    """The bracket of a parsed :func:`to_json` document (``data`` is not changed)."""
    data = dict(data)
    fmt = data.pop("format", None)
    if fmt != JSON_FORMAT:
        raise BracketError(f"format = {fmt!r}; expected {JSON_FORMAT!r}")
    history = tuple(Probe(n=int(p["n"]), h=float(p["h"]), flowing=bool(p["flowing"]),
                          decided=bool(p.get("decided", True)))
                    for p in data.pop("history", []))
    return Bracket(history=history, **data)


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
    """Run an h_stop probe until it is classified flowing or arrested (:func:`classify_probe`).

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
        verdict = classify_probe(ts, d=scene.d, threshold=self.threshold, window=self.window)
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
            raise BracketError(
                f"the lowest probe ({n_min} beads: hstop.h_min_over_d above the layer that "
                f"fills the bed gaps) is not below the starting probe ({n_max} beads, "
                "hstop.h_max_over_d): raise h_max_over_d")
        bracket, record = start(n_max=n_max, n_min=n_min), {"probes": []}
    else:
        record, bracket = read_step(previous)
    n = next_probe_n(bracket)
    scene = Scene.from_dict({**scene_params, "n_particles": n, "mpi_ranks": mpi_ranks})
    controller = ProbeController(threshold=threshold, window=window, probe_time=probe_time)
    run_dir = probe_dir(probe_root, n)
    restart_from = delete_above = None
    if bracket.n_flow is not None:
        source = probe_dir(probe_root, bracket.n_flow)
        restart_from, dump = last_segment(source)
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
    bracket = update(bracket, n, h, flowing, decided=decided)
    probe = {"n": n, "h_over_d": h, "flowing": flowing, "decided": decided,
             "reason": manifest["verdict"]["reason"],
             "simulated_time": manifest["simulated_time"],
             "wall_seconds": manifest["wall_seconds"], "run": str(run_dir)}
    word = ("flowing" if flowing else "arrested") if decided else "undecided"
    log(f"probe N = {n}: h = {h:.2f} d, {word} ({probe['reason']})")
    out = {"bracket": json.loads(to_json(bracket)), "probes": record["probes"] + [probe],
           "status": status(bracket, tolerance_over_d)}
    atomic_write_text(output, json.dumps(out, indent=1))
    return out


def run_chain(out_dir: str | Path, *, scene_params: Mapping, n_min: int, n_max: int,
              settings: Mapping[str, Any], mpi_ranks: int = 1,
              log: Callable[[str], None] = print) -> Path:
    """The whole bisection in ``out_dir``, one :func:`hstop_step` after another (as the
    workflow's checkpoint chain runs it) until its status is no longer ``"probing"`` or
    ``settings["max_probes"]`` steps are done; a killed chain resumes at its last finished
    step. ``settings`` is the config's ``hstop`` section. Returns the last step's JSON."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    previous = None
    for k in range(settings["max_probes"]):
        step = out_dir / f"step~{k}.json"
        if not step.exists():
            hstop_step(previous, step, scene_params=scene_params, n_min=n_min, n_max=n_max,
                       probe_root=out_dir, threshold=settings["threshold"],
                       window=settings["window"], probe_time=settings["probe_time"],
                       tolerance_over_d=settings["tolerance_over_d"], mpi_ranks=mpi_ranks,
                       log=log)
        previous = step
        if json.loads(step.read_text())["status"] != "probing":
            break
    assert previous is not None  # max_probes >= 2 (schema)
    return previous


def lowest_probe_n(scene_params: Mapping, n_min: int, n_max: int,
                   probe_root: str | Path) -> int:
    """Bead count of the lowest h_stop probe on the case's bed (:func:`min_probe_n`).

    ``n_min`` (the config's ``hstop.h_min_over_d`` on the base) is taken as the height wanted
    above the layer that fills the bed gaps. The bed is the one the case builds: its achieved
    coverage from ``bed.json`` of the starting probe when it exists, else from the same
    sphere count :func:`granflow.model.bed.bed_count` gives.
    """

    scene = Scene.from_dict({**scene_params, "n_particles": n_max, "mpi_ranks": 1})
    info = probe_dir(probe_root, n_max) / "bed.json"
    coverage = math.nan
    if info.exists():
        coverage = float(json.loads(info.read_text()).get("bed_coverage", math.nan))
    if not math.isfinite(coverage):
        n_bed = bed_count(scene.lx, scene.ly, scene.bed_diameter, scene.bed.coverage)
        coverage = coverage_of(n_bed, scene.bed_diameter, scene.lx, scene.ly)
    per_d = BEADS_PER_D3 * scene.box.area_d2()
    return min_probe_n(n_min / per_d, scene.bed.lambda_over_d, coverage, per_d)


def hstop_summary(step_json: str | Path, *, theta: float, gamma: float, lambda_over_d: float,
                  tolerance_over_d: float) -> dict[str, Any]:
    """The h_stop of a finished chain: value +- half width, or a bound, and its cost."""
    record, bracket = read_step(step_json)
    res = result(bracket)
    return {"theta": theta, "gamma": gamma, "lambda_over_d": lambda_over_d,
            "status": status(bracket, tolerance_over_d), "kind": res.kind, "h_stop_over_d": res.h_stop,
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
