"""Probe chains, pure: a 1-D search along one axis, its next probe, each probe's verdict, its
bracket.

A chain runs one pile at one point after another of one :class:`Axis` until the point where
it stops flowing is bracketed: the bead count N at fixed (theta, Gamma) for h_stop (paper
Sec. 3.1, :class:`StepPlan`), the relative acceleration Gamma at fixed (h, theta) for Fig. 1
(:class:`GammaPlan`). Along both axes a pile flows above the point sought and arrests below
it. No LIGGGHTS and no files here: :mod:`granflow.run.chain_run` runs the probes and keeps the
steps.

A chain is a list of :class:`Probe` (axis value ``x``, verdict, the probe whose last state it
continues from). A plan says, from that list alone, what comes next (``next_probe``), where
the chain stands (``status``, one word of :data:`STATUSES`) and what it found (``bracket``:
the flowing and the arrested probe that bound the point, and a :data:`KINDS` word).

**Step-down along N** (:class:`StepPlan`, the paper's protocol):

1. **Entry.** Until a probe flows, piles are launched at theta itself (settled, tilted to
   theta, no steeper launch): first ``n_entry`` (a neighbour's h_stop plus a margin, or the
   lowest probe), then upwards by ``step_n``, doubling, up to ``n_max``. A launched pile that
   arrests says only that it did not start (h below h_start): it bounds nothing.
2. **Descent.** Every later probe is cut from ``f``, the smallest flowing probe: its top beads
   deleted down to ``n``. With no arrest below ``f`` the cut is ``max(step_n, coarse_fraction
   x f.n)``; once an arrest lies more than :data:`BISECT_STEPS` steps below ``f`` the next
   probe is their midpoint; otherwise ``f.n - step_n``, the paper's small step.
3. **End.** ``converged`` when an arrest cut from ``f`` itself lies at most one step below
   ``f`` and within ``tolerance_over_d`` of it (half the N-based bracket), or one bead below;
   an arrest cut from ``f`` by more than a step is followed by the one-step cut;
   ``below_range`` when ``n_min`` flows; ``no_entry`` when nothing flowed up to ``n_max``;
   ``max_probes`` when the cap is reached first. The arrest that closes the bracket is thus
   always a cut of at most one step from a state checked to be flowing.

**Bisection along Gamma** (:class:`GammaPlan`, Gamma in [gamma_min, gamma_max], 0 <
gamma_min < gamma_max):

* ``start = "rest"`` (Gamma_start): the first probe is a pile settled and tilted to theta
  without vibration (Gamma = 0). If it flows, the pile needs no vibration: ``zero``. Every
  later probe raises Gamma on the arrested pile (the state of the largest Gamma seen
  arrested).
* ``start = "flow"`` (Gamma_stop): the first probe is a flowing pile at ``gamma_max``; if it
  arrests, ``above_range``. Every later probe lowers Gamma on the flowing pile (the state of
  the smallest Gamma seen flowing).

``gamma_arrest`` is the largest Gamma in the range seen arrested, ``gamma_flow`` the smallest
seen flowing (an unseen end stands for its range end). The next Gamma is the geometric
midpoint of the widest (in log Gamma) gap between the ends and the undecided probes that is
still wider than the tolerance; when no gap is and an end is still unseen, that range end
itself. ``converged`` when ``gamma_flow - gamma_arrest <= tolerance (gamma_flow +
gamma_arrest) / 2``; ``below_range`` (flowing at gamma_min), ``above_range`` (arrested at
gamma_max), ``undecided`` (the first probe undecided), ``stalled`` (no gap wider than the
tolerance left, nothing else to probe). An undecided probe moves neither end.

Verdict of one step-down probe (:func:`layer_verdict`): arrested as soon as a window shows no
bulk motion: fewer than ``mobile_fraction`` of the beads moved more than ``mobile_over_d`` d
(only a few beads at the free surface rearrange), or the layer's mean displacement down the
slope is below ``mobile_over_d`` d (beads rattling on a vibrated base move, the layer does
not); flowing only after ``observation_time`` of flow without such a window. The Gamma
chain's probes take the mean-velocity verdict of
:func:`granflow.run.hstop_search.sequential_verdict`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Literal, Mapping, Sequence

import numpy as np

Verdict = Literal["flowing", "arrested", "undecided"]
Status = Literal["probing", "converged", "zero", "below_range", "above_range", "no_entry",
                 "undecided", "stalled", "max_probes"]
#: what each status word of a chain says (one vocabulary for every chain)
STATUSES: dict[str, str] = {
    "probing": "the chain has a probe left to run",
    "converged": "the point is bracketed within the tolerance",
    "zero": "the Gamma chain's rest start flowed: no vibration needed (Gamma_a = 0)",
    "below_range": "flowing at the lowest point of the range",
    "above_range": "arrested at the highest point of the range",
    "no_entry": "no pile launched at theta flowed up to the highest point",
    "undecided": "the first probe stayed undecided",
    "stalled": "nothing left to probe between the bracket's ends and the undecided probes",
    "max_probes": "the probe cap was reached first",
}
Kind = Literal["value", "zero", "upper_bound", "lower_bound", "no_entry", "undecided",
               "pending"]
#: what each kind of a chain's result says
KINDS: dict[str, str] = {
    "value": "bracketed between an arrested and a flowing probe",
    "zero": "flows at the lowest point without any search (Gamma_a = 0)",
    "upper_bound": "flows at the lowest point of the range: below the flowing probe",
    "lower_bound": "arrests at the highest point of the range: above the arrested probe",
    "no_entry": "nothing flowed up to the highest point: no value",
    "undecided": "the first probe stayed undecided",
    "pending": "the chain ended before its bracket was closed",
}
#: a hint arrest more than this many steps below the smallest flowing probe is bisected to
BISECT_STEPS = 4


class ChainError(ValueError):
    """A probe or plan inconsistent with the chain; the message names the values."""


@dataclass(frozen=True)
class Axis:
    """The axis a chain searches along: its name, the key of a probe's value in a step file,
    and whether its values are whole numbers."""

    name: str
    key: str
    integer: bool


#: bead count of the layer (h_stop chains)
N_AXIS = Axis("N", "n", integer=True)
#: relative acceleration of the base (the phase diagram's chains)
GAMMA_AXIS = Axis("Gamma", "gamma", integer=False)


@dataclass(frozen=True)
class Probe:
    """One finished probe of a chain.

    ``x``: where on the chain's axis; ``source``: index (in the chain) of the probe whose last
    state it continues from, None for a fresh pile; ``h_over_d``: measured free surface above
    the bed top; ``h_nominal_over_d``: N-based height; ``t_arrest``: s of flow until its
    arrest was called (None otherwise).
    """

    x: float
    verdict: Verdict
    source: int | None = None
    h_over_d: float = math.nan
    h_nominal_over_d: float = math.nan
    t_arrest: float | None = None

    @property
    def flowing(self) -> bool:
        return self.verdict == "flowing"

    @property
    def decided(self) -> bool:
        return self.verdict != "undecided"

    def to_dict(self, axis: Axis) -> dict[str, Any]:
        """The probe as a step file keeps it (its value under ``axis.key``)."""
        return {axis.key: int(self.x) if axis.integer else float(self.x),
                "h_over_d": self.h_over_d, "h_nominal_over_d": self.h_nominal_over_d,
                "verdict": self.verdict, "source": self.source, "t_arrest": self.t_arrest}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], axis: Axis) -> "Probe":
        x = data[axis.key]
        return cls(x=int(x) if axis.integer else float(x), verdict=data["verdict"],
                   source=None if data.get("source") is None else int(data["source"]),
                   h_over_d=float(data["h_over_d"]),
                   h_nominal_over_d=float(data["h_nominal_over_d"]),
                   t_arrest=None if data.get("t_arrest") is None else float(data["t_arrest"]))


@dataclass(frozen=True)
class NextProbe:
    """What to run next: at ``x``, continuing from probe ``source`` (None: a fresh pile)."""

    x: float
    source: int | None


@dataclass(frozen=True)
class Bracket:
    """What a chain found: a :data:`KINDS` word and the probes that bound the point (the
    arrested end below it, the flowing end above it; None where there is none)."""

    kind: Kind
    arrested: Probe | None
    flowing: Probe | None
    n_probes: int
    n_undecided: int

    def estimate(self, value: Callable[[Probe], float]) -> tuple[float, float]:
        """(midpoint, half width) of the bracket in ``value`` of its end probes; a bound is
        its one end (half width NaN); NaN for a chain without either."""
        a, f = self.arrested, self.flowing
        if self.kind == "zero":
            return 0.0, 0.0
        if a is not None and f is not None:
            return (value(f) + value(a)) / 2, abs(value(f) - value(a)) / 2
        if self.kind == "upper_bound" and f is not None:
            return value(f), math.nan
        if self.kind == "lower_bound" and a is not None:
            return value(a), math.nan
        return math.nan, math.nan


def _bracket(kind: Kind, probes: Sequence[Probe], arrested: int | None,
             flowing: int | None) -> Bracket:
    return Bracket(kind, None if arrested is None else probes[arrested],
                   None if flowing is None else probes[flowing], len(probes),
                   len({p.x for p in probes if not p.decided}))


def replay(plan: "StepPlan | GammaPlan",
           run: Callable[[NextProbe, Sequence[Probe]], Probe]) -> list[Probe]:
    """A whole chain with ``run(next, probes so far)`` standing in for the probes (tests, and
    what a search costs)."""
    probes: list[Probe] = []
    while (nxt := plan.next_probe(probes)) is not None:
        probes.append(run(nxt, probes))
    return probes


# ---- step-down along N --------------------------------------------------------------------
@dataclass(frozen=True)
class StepPlan:
    """The bead counts a step-down chain may use (on its base) and its steps.

    ``step_n``: beads in one step Δh; ``tolerance_over_d``: the half width of the bracket
    (N-based heights) at which it is converged; ``coarse_fraction``: the share of a flowing
    layer cut while no arrest lies below it (0: the paper's small steps from the entry on).
    """

    n_entry: int
    n_min: int
    n_max: int
    step_n: int
    tolerance_over_d: float
    coarse_fraction: float = 0.25
    max_probes: int = 12

    axis: ClassVar[Axis] = N_AXIS
    #: the format tag of a chain record's ``protocol`` entry
    PROTOCOL: ClassVar[str] = "step_down"

    def __post_init__(self) -> None:
        if not 1 <= self.n_min < self.n_max:
            raise ChainError(f"need 1 <= n_min < n_max; got n_min = {self.n_min}, "
                             f"n_max = {self.n_max}")
        if not self.n_min <= self.n_entry <= self.n_max:
            raise ChainError(f"n_entry = {self.n_entry} outside [n_min, n_max] = "
                             f"[{self.n_min}, {self.n_max}]")
        if self.step_n < 1:
            raise ChainError(f"step_n = {self.step_n}: a step holds at least one bead")
        if not self.tolerance_over_d > 0:
            raise ChainError(f"tolerance_over_d = {self.tolerance_over_d!r} must be > 0")
        if not 0 <= self.coarse_fraction < 1:
            raise ChainError(f"coarse_fraction = {self.coarse_fraction!r}: allowed [0, 1)")
        if self.max_probes < 2:
            raise ChainError(f"max_probes = {self.max_probes}: at least 2")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def status(self, probes: Sequence[Probe]) -> Status:
        """Where the chain stands (see the module docstring)."""
        f = smallest_flowing(probes)
        if f is None:
            if probes and max(p.x for p in probes) >= self.n_max:
                return "no_entry"
        else:
            a = _closing_arrest(probes, f)
            if a is not None and self._closed(probes[f], probes[a]):
                return "converged"
            if a is None and probes[f].x <= self.n_min:
                return "below_range"
        if len(probes) >= self.max_probes:
            return "max_probes"
        return "probing"

    def _closed(self, f: Probe, a: Probe) -> bool:
        """A bracket of one cut of at most a step, within the tolerance (N-based heights:
        the bead counts themselves) or down to one bead."""
        return f.x - a.x <= self.step_n and (
            abs(f.h_nominal_over_d - a.h_nominal_over_d) / 2 <= self.tolerance_over_d
            or f.x - a.x <= 1)

    def next_probe(self, probes: Sequence[Probe]) -> NextProbe | None:
        """The next probe of the chain, or None when it is over (:meth:`status`)."""
        if self.status(probes) != "probing":
            return None
        f = smallest_flowing(probes)
        if f is None:  # the entry: launched piles, upwards from n_entry
            if not probes:
                return NextProbe(self.n_entry, None)
            top = int(max(p.x for p in probes))
            return NextProbe(min(self.n_max, top + self.step_n * 2 ** (len(probes) - 1)), None)
        nf = int(probes[f].x)
        a = _closing_arrest(probes, f)
        if a is not None:  # an arrest cut from f: one step from f, then halve below a step
            if nf - probes[a].x > self.step_n:
                return NextProbe(nf - self.step_n, f)
            return NextProbe((int(probes[a].x) + nf) // 2, f)
        hint = _hint_arrest(probes, f)
        if hint is None:
            cut = max(self.step_n, int(round(self.coarse_fraction * nf)))
            return NextProbe(max(self.n_min, nf - cut), f)
        if nf - probes[hint].x > BISECT_STEPS * self.step_n:
            return NextProbe((int(probes[hint].x) + nf) // 2, f)
        return NextProbe(max(self.n_min, nf - self.step_n, 1), f)

    def bracket(self, probes: Sequence[Probe]) -> Bracket:
        """The smallest flowing probe and the arrest cut from it (``value``; a chain stopped
        at ``max_probes`` with a closing arrest still gives its wider bracket), the lowest
        probe flowing (``upper_bound``), ``no_entry`` or ``pending``."""
        f = smallest_flowing(probes)
        if f is None:
            kind: Kind = "no_entry" if self.status(probes) == "no_entry" else "pending"
            return _bracket(kind, probes, None, None)
        a = _closing_arrest(probes, f)
        if a is None:
            kind = "upper_bound" if probes[f].x <= self.n_min else "pending"
            return _bracket(kind, probes, None, f)
        return _bracket("value", probes, a, f)


def smallest_flowing(probes: Sequence[Probe]) -> int | None:
    """Index of the smallest flowing probe (the latest of equal ``x``), or None."""
    best = None
    for i, p in enumerate(probes):
        if p.flowing and (best is None or p.x <= probes[best].x):
            best = i
    return best


def _closing_arrest(probes: Sequence[Probe], f: int) -> int | None:
    """The largest arrest cut from probe ``f`` itself (below it), or None."""
    cut = [i for i, p in enumerate(probes) if p.verdict == "arrested" and p.source == f
           and p.x < probes[f].x]
    return max(cut, key=lambda i: probes[i].x) if cut else None


def _hint_arrest(probes: Sequence[Probe], f: int) -> int | None:
    """The largest arrest below ``f`` cut from any flowing probe (launched ones bound
    nothing), or None."""
    cut = [i for i, p in enumerate(probes) if p.verdict == "arrested"
           and p.source is not None and p.x < probes[f].x]
    return max(cut, key=lambda i: probes[i].x) if cut else None


# ---- bisection along Gamma ----------------------------------------------------------------
@dataclass(frozen=True)
class GammaPlan:
    """The Gamma range of a phase-diagram chain, where its pile starts (``rest`` or
    ``flow``), its tolerance (the bracket's width over its midpoint) and its probe cap."""

    start: Literal["rest", "flow"]
    gamma_min: float
    gamma_max: float
    tolerance: float
    max_probes: int = 12

    axis: ClassVar[Axis] = GAMMA_AXIS
    PROTOCOL: ClassVar[str] = "gamma_bisection"
    STARTS: ClassVar[tuple[str, ...]] = ("rest", "flow")

    def __post_init__(self) -> None:
        if self.start not in self.STARTS:
            raise ChainError(f"start = {self.start!r}: allowed {self.STARTS}")
        if not (math.isfinite(self.gamma_min) and math.isfinite(self.gamma_max)
                and 0 < self.gamma_min < self.gamma_max):
            raise ChainError(f"need 0 < gamma_min < gamma_max; got gamma_min = "
                             f"{self.gamma_min!r}, gamma_max = {self.gamma_max!r}")
        if not self.tolerance > 0:
            raise ChainError(f"tolerance = {self.tolerance!r} must be > 0")
        if self.max_probes < 1:
            raise ChainError(f"max_probes = {self.max_probes}: at least 1")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    # ---- the ends ----------------------------------------------------------------------
    def _in_range(self, probes: Sequence[Probe]) -> list[int]:
        """Decided probes inside [gamma_min, gamma_max] (the rest start at 0 is not)."""
        return [i for i, p in enumerate(probes) if p.decided and
                self.gamma_min * (1 - 1e-12) <= p.x <= self.gamma_max * (1 + 1e-12)]

    def flow_end(self, probes: Sequence[Probe]) -> int | None:
        """Index of the smallest Gamma in the range seen flowing, or None."""
        i = [k for k in self._in_range(probes) if probes[k].flowing]
        return min(i, key=lambda k: probes[k].x) if i else None

    def arrest_end(self, probes: Sequence[Probe]) -> int | None:
        """Index of the largest Gamma in the range seen arrested, or None."""
        i = [k for k in self._in_range(probes) if not probes[k].flowing]
        return max(i, key=lambda k: probes[k].x) if i else None

    def _ends(self, probes: Sequence[Probe]) -> tuple[float | None, float | None]:
        a, f = self.arrest_end(probes), self.flow_end(probes)
        return (None if a is None else probes[a].x), (None if f is None else probes[f].x)

    def within(self, lo: float, hi: float) -> bool:
        """Whether [lo, hi] is at most ``tolerance`` of its midpoint wide."""
        return hi - lo <= self.tolerance * (hi + lo) / 2 * (1 + 1e-12)

    def _next(self, probes: Sequence[Probe]) -> float | None:
        """The next Gamma, or None when nothing is left to probe (module docstring)."""
        if not probes:
            return 0.0 if self.start == "rest" else self.gamma_max
        first = probes[0]
        if not first.decided or (self.start == "rest") == first.flowing:
            return None
        lo, hi = self._ends(probes)
        if (lo is not None and _same(lo, self.gamma_max)) or \
                (hi is not None and _same(hi, self.gamma_min)):
            return None
        a_end = lo if lo is not None else self.gamma_min
        b_end = hi if hi is not None else self.gamma_max
        undecided = sorted({p.x for p in probes if not p.decided})
        points = [a_end] + [g for g in undecided if a_end < g < b_end] + [b_end]
        gaps = [(math.log(b / a), a, b) for a, b in zip(points[:-1], points[1:])
                if not self.within(a, b)]
        if gaps:
            _, a, b = max(gaps)
            return math.sqrt(a * b)
        probed = [p.x for p in probes]
        if lo is None and not any(_same(g, self.gamma_min) for g in probed):
            return self.gamma_min
        if hi is None and not any(_same(g, self.gamma_max) for g in probed):
            return self.gamma_max
        return None

    def status(self, probes: Sequence[Probe]) -> Status:
        """Where the chain stands (see the module docstring)."""
        if probes:
            first = probes[0]
            if not first.decided:
                return "undecided"
            if self.start == "rest" and first.flowing:
                return "zero"
            if self.start == "flow" and not first.flowing:
                return "above_range"
            lo, hi = self._ends(probes)
            if lo is not None and hi is not None and self.within(lo, hi):
                return "converged"
            if hi is not None and _same(hi, self.gamma_min):
                return "below_range"
            if lo is not None and _same(lo, self.gamma_max):
                return "above_range"
            if self._next(probes) is None:
                return "stalled"
        return "max_probes" if len(probes) >= self.max_probes else "probing"

    def source(self, probes: Sequence[Probe]) -> int | None:
        """The probe whose last state the next probe continues from: the largest Gamma seen
        arrested (the rest start included) from rest, the smallest seen flowing from flow;
        None before the first probe (a fresh pile)."""
        want = "arrested" if self.start == "rest" else "flowing"
        i = [k for k, p in enumerate(probes) if p.verdict == want]
        if not i:
            return None
        pick = max if self.start == "rest" else min
        return pick(i, key=lambda k: probes[k].x)

    def next_probe(self, probes: Sequence[Probe]) -> NextProbe | None:
        """The next probe of the chain, or None when it is over (:meth:`status`)."""
        if self.status(probes) != "probing":
            return None
        return NextProbe(self._next(probes), self.source(probes))

    def bracket(self, probes: Sequence[Probe]) -> Bracket:
        """The largest Gamma seen arrested and the smallest seen flowing: ``value`` once
        converged; ``zero``; ``upper_bound`` (flowing at gamma_min, or stalled with a
        flowing end only); ``lower_bound`` (arrested at gamma_max, or the flow start
        arrested); ``undecided``; else ``pending``."""
        a, f = self.arrest_end(probes), self.flow_end(probes)
        st = self.status(probes)
        if st == "zero":
            return _bracket("zero", probes, None, 0)
        if st == "undecided":
            return _bracket("undecided", probes, None, None)
        if a is not None and f is not None:
            return _bracket("value" if st == "converged" else "pending", probes, a, f)
        if st == "below_range" or (st == "stalled" and f is not None):
            return _bracket("upper_bound", probes, None, f)
        if st == "above_range":
            return _bracket("lower_bound", probes, a, None)
        return _bracket("pending", probes, a, f)

    def expected_probes(self) -> int:
        """Probes of a chain whose boundary lies inside the range, away from its ends: the
        start probe and the log-Gamma bisections down to the tolerance."""
        tol = self.tolerance
        r = (1 + tol / 2) / (1 - tol / 2) if tol < 2 else math.inf
        width = math.log(self.gamma_max / self.gamma_min)
        k = 0 if r == math.inf else max(0, math.ceil(math.log2(width / math.log(r)) - 1e-12))
        return 1 + k


def _same(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(abs(a), abs(b), 1e-300)


#: the plan of each protocol a step file may name
PLANS: dict[str, type[StepPlan] | type[GammaPlan]] = {StepPlan.PROTOCOL: StepPlan,
                                                      GammaPlan.PROTOCOL: GammaPlan}


def plan_of(protocol: str, plan: Mapping[str, Any]) -> StepPlan | GammaPlan:
    """The plan a step file records under ``protocol``."""
    if protocol not in PLANS:
        raise ChainError(f"protocol = {protocol!r}: allowed {sorted(PLANS)}")
    return PLANS[protocol](**plan)


# ---- the verdict of one step-down probe ---------------------------------------------------
@dataclass(frozen=True)
class Mobility:
    """How a layer moved over one window: the fraction of its beads whose net displacement
    exceeds ``mobile_over_d`` d, and its mean displacement along the flow (x), in d."""

    fraction: float
    mean_dx_over_d: float


def layer_mobility(times: np.ndarray, ids: Sequence[np.ndarray],
                   positions: Sequence[np.ndarray], *, box_lengths: tuple[float, float],
                   d: float, mobile_over_d: float) -> Mobility:
    """The :class:`Mobility` of the beads over the snapshots.

    The path of each bead is the sum of its minimum-image steps in x and y (periodic, box
    lengths ``box_lengths``) between consecutive snapshots, so a bead that crosses the
    periodic boundary is followed; steps must stay below half a box. Beads present in every
    snapshot count (the others are refused: a chain deletes beads only before a probe).

    Parameters
    ----------
    times : array of float
        Snapshot times (s), increasing; at least two.
    ids : sequence of int arrays
        Atom ids of each snapshot.
    positions : sequence of (n, 3) float arrays
        Positions (m) of each snapshot, rows in the order of its ``ids``.
    box_lengths : (float, float)
        Periodic lengths in x and y (m).
    d : float
        Bead diameter (m).
    mobile_over_d : float
        Displacement (in d) above which a bead counts as mobile.

    Returns
    -------
    Mobility
        ``fraction`` in [0, 1]; ``mean_dx_over_d`` the mean net x-displacement / d.
    """
    times = np.asarray(times, dtype=float)
    if times.size < 2 or len(ids) != times.size or len(positions) != times.size:
        raise ValueError(f"need >= 2 snapshots with ids and positions; got {times.size} times,"
                         f" {len(ids)} id sets and {len(positions)} position sets")
    if not (d > 0 and mobile_over_d > 0):
        raise ValueError(f"d = {d!r} and mobile_over_d = {mobile_over_d!r} must be > 0")
    order0 = np.argsort(ids[0])
    ref_ids = np.asarray(ids[0])[order0]
    prev = np.asarray(positions[0], dtype=float)[order0]
    path = np.zeros_like(prev)
    lengths = np.array([box_lengths[0], box_lengths[1]], dtype=float)
    for snap_ids, pos in zip(ids[1:], positions[1:]):
        order = np.argsort(snap_ids)
        if not np.array_equal(np.asarray(snap_ids)[order], ref_ids):
            raise ValueError("the snapshots hold different beads: a bead was added or deleted")
        now = np.asarray(pos, dtype=float)[order]
        step = now - prev
        step[:, :2] -= lengths * np.round(step[:, :2] / lengths)
        path += step
        prev = now
    if not path.size:
        return Mobility(0.0, 0.0)
    moved = np.linalg.norm(path, axis=1) > mobile_over_d * d
    return Mobility(float(moved.mean()), float(path[:, 0].mean() / d))


@dataclass(frozen=True)
class LayerVerdict:
    """A probe's verdict after some windows: ``decided`` False while it may still arrest."""

    decided: bool
    verdict: Verdict | None
    t_arrest: float | None
    reason: str


def layer_verdict(window_ends: Sequence[float], mobility: Sequence[Mobility], *,
                  observation_time: float, mobile_fraction_max: float,
                  mobile_over_d: float) -> LayerVerdict:
    """The verdict from the :class:`Mobility` of each finished window (s of flow at its end).

    Arrested at the first window without bulk motion: fewer than ``mobile_fraction_max`` of
    the beads moved more than ``mobile_over_d`` d, or the layer as a whole moved less than
    ``mobile_over_d`` d down the slope (beads that rattle on a vibrated base move, the layer
    does not); flowing once ``observation_time`` s of flow are done without such a window;
    undecided before.
    """
    if not observation_time > 0:
        raise ValueError(f"observation_time = {observation_time!r} must be > 0 s")
    for t, m in zip(window_ends, mobility):
        if m.fraction < mobile_fraction_max:
            return LayerVerdict(True, "arrested", float(t),
                                f"arrested at {t:.3g} s: {100 * m.fraction:.2g} % of the beads "
                                f"moved (< {100 * mobile_fraction_max:g} %)")
        if abs(m.mean_dx_over_d) < mobile_over_d:
            return LayerVerdict(True, "arrested", float(t),
                                f"arrested at {t:.3g} s: the layer moved {m.mean_dx_over_d:.2g} d "
                                f"down the slope (< {mobile_over_d:g} d), {100 * m.fraction:.2g} "
                                "% of its beads more than that")
    done = float(window_ends[-1]) if len(window_ends) else 0.0
    if done >= observation_time * (1 - 1e-9):
        last = mobility[-1]
        return LayerVerdict(True, "flowing", None,
                            f"flowing: {100 * last.fraction:.3g} % of the beads still moved, "
                            f"the layer {last.mean_dx_over_d:.3g} d, after {done:.3g} s >= "
                            f"observation_time {observation_time:g} s")
    return LayerVerdict(False, None, None, f"undecided after {done:.3g} s of flow")
