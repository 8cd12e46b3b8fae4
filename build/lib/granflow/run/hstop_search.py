"""The h_stop search, pure: probe verdicts, the bracket, where to probe next (paper Sec. 3.1).

No LIGGGHTS and no files: :mod:`granflow.run.hstop` runs the probes and stores the state.

Verdict (:func:`classify_probe`, the probe rule): with ``m1``, ``m2`` the means of the bulk
``mean_vx`` over the previous and the last window (batch-means error ``se``,
:func:`granflow.run.steady.window_stats`) and ``v_c = threshold sqrt(g d)``, a probe is
arrested iff ``|m2| < v_c`` and ``|m2| - |m1| <= max(drift_tolerance |m2|, n_sigma se)``;
undecided while above ``v_c`` and still decelerating by more than that, or shorter than two
windows; flowing otherwise. :func:`sequential_verdict` decides as soon as it is decided: the
same flowing verdicts at the same time, and an arrest already when the whole last half window
lies below ``v_c`` and does not grow (:func:`early_arrest`).

Bracket (:class:`Bracket`, on the bead count N; heights are measured free-surface heights
above the bed top, in d): the smallest flowing and the largest arrested N. A probe still
undecided at its time limit moves neither end. Result (:func:`result`): ``h_stop = (h_flow +
h_arrest) / 2 +- |h_flow - h_arrest| / 2``, or ``< h_flow(n_min)`` (``upper_bound``), or
``>= h_arrest(n_max)`` (``lower_bound``), or ``undecided`` (the probe at ``n_max`` undecided).

Where to probe (:func:`next_n` with a :class:`Plan`): a guess from a neighbouring case
(:func:`guess_from`: h_stop at the same Gamma and the neighbouring theta, or at the same theta
and the neighbouring Gamma) is probed first on its flowing side, then on its arrested side.
A side that does not confirm is left by a gallop (steps of ``Plan.step`` beads, doubling) until
the bracket is closed, then bisected: a wrong guess costs probes, never a wrong result. A
probe undecided before anything flowed sends the search to ``n_max`` at once. Without
a guess the plan is the plain bisection: ``n_max``, then ``n_min``, then midpoints
(:func:`next_probe_n`).
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Any, Literal, Mapping, Sequence

import numpy as np
import xarray as xr

from granflow.reduce.scaling import velocity_scale
from granflow.run.chain import Status
from granflow.run.steady import MIN_SAMPLES, N_BATCHES, N_SIGMA, window_stats

#: the drift a probe's bulk velocity may show and still count as not growing, relative to its
#: last-window mean (a fixed parameter of the probe rule, not a config key)
PROBE_DRIFT_TOLERANCE = 0.02
#: the format tag of a bracket's JSON (data, not a module path: the step files of finished
#: chains carry it, so it stays what it was when the module was granflow.hstop)
JSON_FORMAT = "granflow.hstop.bracket/1"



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



# ---- decide as soon as it is decided ------------------------------------------------------
def early_arrest(ts: xr.Dataset, *, d: float, threshold: float, window: float,
                 min_samples: int = MIN_SAMPLES) -> ProbeVerdict | None:
    """An arrest established within the last window, before :func:`classify_probe` has two.

    Arrested when every finite sample of ``|mean_vx|`` in the last ``window`` (s) lies below
    ``threshold sqrt(g d)`` and the mean of its second half does not exceed that of its first
    half; None otherwise (or when the series is shorter than one window).
    :func:`sequential_verdict` asks it over half the probe rule's window.
    """
    time = np.asarray(ts["time"].values, dtype=float)
    values = np.abs(np.asarray(ts["mean_vx"].values, dtype=float))
    if time.size < 2 or time[-1] - time[0] < window * (1 - 1e-9):
        return None
    last = (time > time[-1] - window) & np.isfinite(values)
    if last.sum() < 2 * min_samples:
        return None
    v = values[last] / velocity_scale(d)
    t = time[last]
    first, second = v[t <= np.median(t)], v[t > np.median(t)]
    if not (v.max() < threshold and second.mean() <= first.mean()):
        return None
    return ProbeVerdict(flowing=False, decided=True,
                        reason=f"arrested early: max |mean_vx|/sqrt(gd) = {v.max():.3g} < "
                               f"{threshold:g} over the last {window:g} s, not growing",
                        mean_vx_over_sqrt_gd=float(np.mean(v)), threshold=threshold)


def sequential_verdict(ts: xr.Dataset, *, d: float, threshold: float,
                       window: float) -> ProbeVerdict:
    """:func:`classify_probe` once it is decided; before that, :func:`early_arrest` if any.

    A flowing verdict is never given earlier than :func:`classify_probe` gives it.
    """
    verdict = classify_probe(ts, d=d, threshold=threshold, window=window)
    if verdict.decided:
        return verdict
    return early_arrest(ts, d=d, threshold=threshold, window=window / 2) or verdict


def verdict_after_segments(ts: xr.Dataset, ends: Sequence[float], rule: Any, *, d: float,
                           threshold: float, window: float) -> tuple[str, float]:
    """("flowing" / "arrested" / "undecided", when) of ``rule`` (:func:`classify_probe` or
    :func:`sequential_verdict`) judged after each segment ending at ``ends`` (s, on the
    series' clock), as the probe controller judges it; "undecided" at the last end."""
    for t_end in ends:
        part = ts.sel(time=slice(None, float(t_end) + 1e-9))
        if part.sizes["time"] < 2:
            continue
        v = rule(part, d=d, threshold=threshold, window=window)
        if v.decided:
            return ("flowing" if v.flowing else "arrested"), float(t_end)
    return "undecided", float(ends[-1])


# ---- start from what is known -------------------------------------------------------------
@dataclass(frozen=True)
class Neighbour:
    """What a neighbouring case's chain knows: its result kind and its bracket's heights."""

    theta: float
    gamma: float
    kind: str
    h_flow: float | None = None
    h_arrest: float | None = None


@dataclass(frozen=True)
class Guess:
    """Heights h/d to probe first: ``h_high`` expected to flow, ``h_low`` to arrest (None:
    probe ``n_min``). A guess, never a bound."""

    h_high: float
    h_low: float | None
    source: str


def guess_from(theta: float, gamma: float, neighbours: Sequence[Neighbour],
               half_width: float) -> Guess | None:
    """The guess for (theta, gamma) from finished neighbours, or None.

    In order: the same Gamma on both sides in theta (interpolated linearly); the same theta at
    the nearest Gamma; the same Gamma at the nearest theta. The guess brackets that value by
    +- ``half_width``. Failing those, an upper bound at the same theta or a smaller theta
    (h_stop falls with theta) gives ``h_high`` only. None when a chain at the same theta
    ended undecided: its starting pile was still decelerating, so start from ``n_max``.
    """
    if any(n.theta == theta and n.kind == "undecided" for n in neighbours):
        return None
    values = [n for n in neighbours if n.kind == "value"]
    same_g = [n for n in values if n.gamma == gamma and n.theta != theta]
    below = [n for n in same_g if n.theta < theta]
    above = [n for n in same_g if n.theta > theta]
    centre = source = None
    if below and above:
        a = max(below, key=lambda n: n.theta)
        b = min(above, key=lambda n: n.theta)
        w = (theta - a.theta) / (b.theta - a.theta)
        centre = (1 - w) * _mid(a) + w * _mid(b)
        source = f"theta {a.theta:g}, {b.theta:g} deg at Gamma {gamma:g}"
    else:
        same_t = [n for n in values if n.theta == theta and n.gamma != gamma]
        pick = (min(same_t, key=lambda n: abs(n.gamma - gamma)) if same_t else
                min(same_g, key=lambda n: abs(n.theta - theta)) if same_g else None)
        if pick is not None:
            centre, source = _mid(pick), f"theta {pick.theta:g} deg, Gamma {pick.gamma:g}"
    if centre is not None:
        return Guess(centre + half_width, max(centre - half_width, 0.0), source)
    bounds = [n for n in neighbours if n.kind == "upper_bound" and n.h_flow is not None
              and (n.theta == theta or (n.gamma == gamma and n.theta < theta))]
    if bounds:
        n = min(bounds, key=lambda n: n.h_flow)
        return Guess(n.h_flow, None, f"upper bound at theta {n.theta:g} deg, Gamma {n.gamma:g}")
    return None


def _mid(n: Neighbour) -> float:
    return (n.h_flow + n.h_arrest) / 2


@dataclass(frozen=True)
class Plan:
    """Where a chain probes before it bisects (bead counts): ``first`` (expected to flow),
    then ``low`` (expected to arrest; None: ``n_min``), leaving an unconfirmed side by
    ``step`` beads, doubling at each probe."""

    first: int
    low: int | None
    step: int

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def plain_plan(n_min: int, n_max: int) -> Plan:
    """Today's bisection: ``n_max``, ``n_min``, then midpoints."""
    return Plan(first=n_max, low=None, step=n_max)


def plan_for(guess: Guess | None, *, n_min: int, n_max: int, beads_per_d: float,
             fill_over_d: float, step_over_d: float) -> Plan:
    """The plan of a guess (:func:`plain_plan` without one); heights become bead counts as
    ``ceil(beads_per_d (fill_over_d + h))``, clipped to ``[n_min, n_max]``."""
    if guess is None:
        return plain_plan(n_min, n_max)

    def n_of(h: float) -> int:
        return int(min(max(math.ceil(beads_per_d * (fill_over_d + h)), n_min), n_max))

    first = n_of(guess.h_high)
    low = None if guess.h_low is None else n_of(guess.h_low)
    if low is not None and low >= first:
        low = None
    return Plan(first=first, low=low, step=max(1, int(round(step_over_d * beads_per_d))))


def next_n(bracket: Bracket, plan: Plan) -> int | None:
    """The next bead count to probe under ``plan``, or None when the search is over."""
    probed = sorted({p.n for p in bracket.history})
    if bracket.n_flow is None:  # nothing flowed yet: from the plan's first, upwards
        if not probed:
            return plan.first
        top = probed[-1]
        if top >= bracket.n_max:
            return None
        if bracket.undecided:  # still decelerating at the cap: no ladder of slow probes
            return bracket.n_max
        return min(bracket.n_max, top + plan.step * 2 ** (len(probed) - 1))
    if bracket.n_arrest is None:  # flowed, nothing arrested: the guess's low side, downwards
        if bracket.n_flow == bracket.n_min:
            return None
        if plan.low is not None and plan.low < bracket.n_flow and plan.low not in probed:
            return plan.low
        bottom = probed[0]
        below = [n for n in probed if n < plan.first and n != plan.low]
        n = max(bracket.n_min, bottom - plan.step * 2 ** len(below))
        if n < bottom:
            return n
    return _next(bracket)


def search_status(bracket: Bracket, tol_over_d: float, plan: Plan) -> Status:
    """:func:`status` of a search that follows ``plan``."""
    s = status(bracket, tol_over_d)
    if s in ("probing", "stalled"):
        return "probing" if next_n(bracket, plan) is not None else "stalled"
    return s


# ---- which chains first ---------------------------------------------------------------------
def chain_order(cases: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the (theta, Gamma) cases in the order their chains should start.

    The smallest Gamma first, steepest theta first (its launched pile flows and decides
    soonest); then every other Gamma in the same theta order, each with the finished chain
    of its theta as guess and warm start.
    """
    gammas = sorted({g for _, g in cases})
    return sorted(range(len(cases)),
                  key=lambda i: (gammas.index(cases[i][1]) > 0, gammas.index(cases[i][1]),
                                 -cases[i][0]))
