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
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import xarray as xr

from granflow.model.scene import G
from granflow.run.steady import (
    DEFAULT_DRIFT_TOLERANCE,
    DEFAULT_MIN_SAMPLES,
    DEFAULT_N_BATCHES,
    DEFAULT_N_SIGMA,
    window_stats,
)

DEFAULT_THRESHOLD = 0.01
DEFAULT_TOL_OVER_D = 0.5
JSON_FORMAT = "granflow.run.hstop.bracket/1"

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
    threshold: float = DEFAULT_THRESHOLD

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def classify_probe(ts: xr.Dataset, *, d: float, threshold: float = DEFAULT_THRESHOLD,
                   window: float, drift_tolerance: float = DEFAULT_DRIFT_TOLERANCE,
                   n_sigma: float = DEFAULT_N_SIGMA, n_batches: int = DEFAULT_N_BATCHES,
                   min_samples: int = DEFAULT_MIN_SAMPLES) -> ProbeVerdict:
    """Classify an h_stop probe run as flowing or arrested (criterion in the module docstring).

    Parameters
    ----------
    ts
        The probe's time series (dimension ``time`` in s, variable ``mean_vx`` in m/s).
    d
        Bead diameter (m).
    threshold
        Arrest threshold on ``|mean_vx| / sqrt(g d)``.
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
    scale = math.sqrt(G * d)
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


def start_from_candidates(candidates: list[int] | tuple[int, ...]) -> Bracket:
    """Empty bracket over the range spanned by a list of candidate N."""
    values = sorted({int(n) for n in candidates})
    if len(values) < 2:
        raise BracketError(f"candidates = {list(candidates)!r}: need at least two distinct N")
    return start(values[-1], values[0])


def status(bracket: Bracket, tol_over_d: float = DEFAULT_TOL_OVER_D) -> Status:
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


def converged(bracket: Bracket, tol_over_d: float = DEFAULT_TOL_OVER_D) -> bool:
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

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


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
    data = json.loads(text)
    fmt = data.pop("format", None)
    if fmt != JSON_FORMAT:
        raise BracketError(f"format = {fmt!r}; expected {JSON_FORMAT!r}")
    history = tuple(Probe(n=int(p["n"]), h=float(p["h"]), flowing=bool(p["flowing"]),
                          decided=bool(p.get("decided", True)))
                    for p in data.pop("history", []))
    return Bracket(history=history, **data)


def save(bracket: Bracket, path: str | os.PathLike) -> None:
    """Write the bracket to ``path`` atomically (temporary file, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as handle:
            handle.write(to_json(bracket) + "\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load(path: str | os.PathLike) -> Bracket:
    return from_json(Path(path).read_text())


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


# ---- thinning a flowing state -------------------------------------------------------------
def n_keep_for_height(z_sorted: np.ndarray, h_target: float) -> int:
    """Beads to keep so the thinned pile's free surface sits at ``h_target``.

    Keeps every bead whose centre height is at or below ``h_target`` (same units as ``z``,
    measured from the bed top); deleting the beads above leaves a surface whose half-density
    point lies at about ``h_target``. ``z_sorted`` need not be sorted; it is sorted if not.
    """
    z = np.asarray(z_sorted, dtype=float).ravel()
    if z.size and np.any(np.diff(z) < 0):
        z = np.sort(z)
    if not np.all(np.isfinite(z)):
        raise ValueError("bead heights contain non-finite values")
    return int(np.searchsorted(z, h_target, side="right"))


def keep_lowest(z: np.ndarray, n: int) -> np.ndarray:
    """Indices (ascending) of the ``n`` lowest beads: the ones kept when deleting down to N."""
    z = np.asarray(z, dtype=float).ravel()
    if not 0 <= n <= z.size:
        raise ValueError(f"n = {n!r} must be in [0, {z.size}] (the beads present)")
    return np.sort(np.argsort(z, kind="stable")[:n])
