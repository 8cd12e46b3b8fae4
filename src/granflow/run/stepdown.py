"""The paper's h_stop protocol, pure: which probe next, the layer's verdict, the result.

Paper, Sec. 3.1: "keeping the angle constant, and gradually decreasing the height h [...]
h_stop is defined as the height at which the system jams and flow ceases upon reducing h back
down: only a few particles at the free surface rearrange, but this does not lead to a bulk
motion." No LIGGGHTS and no files here: :mod:`granflow.run.stepdown_run` runs the probes.

A chain at one (theta, Gamma) is a list of :class:`StepProbe` (bead count ``n``, verdict,
the probe it was cut from). :func:`next_probe` says what comes next:

1. **Entry.** Until a probe flows, piles are launched at theta itself (settled, tilted to
   theta, no steeper launch): first ``plan.n_entry`` (a neighbour's h_stop plus a margin, or
   the lowest probe), then upwards by ``plan.step_n``, doubling, up to ``plan.n_max``. A
   launched pile that arrests says only that it did not start (h below h_start): it bounds
   nothing.
2. **Descent.** Every later probe is cut from ``f``, the smallest flowing probe: its top beads
   deleted down to ``n``. With no arrest below ``f`` the cut is ``max(step_n, coarse_fraction
   x f.n)``; once an arrest lies more than ``BISECT_STEPS`` steps below ``f`` the next probe is
   their midpoint; otherwise ``f.n - step_n``, the paper's small step.
3. **End.** ``converged`` when an arrest cut from ``f`` itself lies at most one step below
   ``f`` and within ``tolerance_over_d`` of it (half the N-based bracket), or one bead below;
   an arrest cut from ``f`` by more than a step is followed by the one-step cut;
   ``below_range`` when ``plan.n_min`` flows; ``no_entry`` when nothing flowed up to ``plan.n_max``; ``max_probes`` when the cap
   is reached first. The arrest that closes the bracket is thus always a cut of at most one
   step from a state checked to be flowing.

Verdict of one probe (:func:`layer_verdict`): arrested as soon as a window shows no bulk
motion: fewer than ``mobile_fraction`` of the beads moved more than ``mobile_over_d`` d (only a
few beads at the free surface rearrange), or the layer's mean displacement down the slope is
below ``mobile_over_d`` d (beads rattling on a vibrated base move, the layer does not);
flowing only after ``observation_time`` of flow without such a window.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal, Mapping, Sequence

import numpy as np

Verdict = Literal["flowing", "arrested"]
Status = Literal["probing", "converged", "below_range", "no_entry", "max_probes"]
#: a hint arrest more than this many steps below the smallest flowing probe is bisected to
BISECT_STEPS = 4
#: the format tag of a chain record's ``protocol`` entry
PROTOCOL = "step_down"


class ChainError(ValueError):
    """A probe or plan inconsistent with the chain; the message names the values."""


@dataclass(frozen=True)
class StepProbe:
    """One finished probe of a chain.

    ``source``: index (in the chain) of the flowing probe it was cut from; None for a pile
    launched at theta. ``t_arrest``: s of flow until its arrest was called (None if flowing).
    """

    n: int
    h_over_d: float
    h_nominal_over_d: float
    verdict: Verdict
    source: int | None = None
    t_arrest: float | None = None

    @property
    def flowing(self) -> bool:
        return self.verdict == "flowing"

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "StepProbe":
        return cls(n=int(data["n"]), h_over_d=float(data["h_over_d"]),
                   h_nominal_over_d=float(data["h_nominal_over_d"]),
                   verdict=data["verdict"],
                   source=None if data.get("source") is None else int(data["source"]),
                   t_arrest=None if data.get("t_arrest") is None else float(data["t_arrest"]))


@dataclass(frozen=True)
class StepPlan:
    """The bead counts a chain may use (on its base) and its steps.

    ``step_n``: beads in one step Δh; ``tolerance_over_d``: the half width of the bracket
    (measured heights) at which it is converged; ``coarse_fraction``: the share of a flowing
    layer cut while no arrest lies below it (0: the paper's small steps from the entry on).
    """

    n_entry: int
    n_min: int
    n_max: int
    step_n: int
    tolerance_over_d: float
    coarse_fraction: float = 0.25
    max_probes: int = 12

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


@dataclass(frozen=True)
class NextProbe:
    """What to run next: ``n`` beads, cut from probe ``source`` (None: launched at theta)."""

    n: int
    source: int | None


# ---- where next ---------------------------------------------------------------------------
def smallest_flowing(probes: Sequence[StepProbe]) -> int | None:
    """Index of the smallest flowing probe (the latest of equal ``n``), or None."""
    best = None
    for i, p in enumerate(probes):
        if p.flowing and (best is None or p.n <= probes[best].n):
            best = i
    return best


def _closing_arrest(probes: Sequence[StepProbe], f: int) -> int | None:
    """The largest arrest cut from probe ``f`` itself (below it), or None."""
    cut = [i for i, p in enumerate(probes) if not p.flowing and p.source == f
           and p.n < probes[f].n]
    return max(cut, key=lambda i: probes[i].n) if cut else None


def _hint_arrest(probes: Sequence[StepProbe], f: int) -> int | None:
    """The largest arrest below ``f`` cut from any flowing probe (launched ones bound
    nothing), or None."""
    cut = [i for i, p in enumerate(probes) if not p.flowing and p.source is not None
           and p.n < probes[f].n]
    return max(cut, key=lambda i: probes[i].n) if cut else None


def status(probes: Sequence[StepProbe], plan: StepPlan) -> Status:
    """Where the chain stands (see the module docstring)."""
    f = smallest_flowing(probes)
    if f is None:
        if probes and max(p.n for p in probes) >= plan.n_max:
            return "no_entry"
    else:
        a = _closing_arrest(probes, f)
        if a is not None and _closed(probes[f], probes[a], plan):
            return "converged"
        if a is None and probes[f].n <= plan.n_min:
            return "below_range"
    if len(probes) >= plan.max_probes:
        return "max_probes"
    return "probing"


def _closed(f: StepProbe, a: StepProbe, plan: StepPlan) -> bool:
    """A bracket of one cut of at most a step, within the tolerance (N-based heights: the
    bead counts themselves) or down to one bead."""
    return f.n - a.n <= plan.step_n and (
        abs(f.h_nominal_over_d - a.h_nominal_over_d) / 2 <= plan.tolerance_over_d
        or f.n - a.n <= 1)


def next_probe(probes: Sequence[StepProbe], plan: StepPlan) -> NextProbe | None:
    """The next probe of the chain, or None when it is over (:func:`status`)."""
    if status(probes, plan) != "probing":
        return None
    f = smallest_flowing(probes)
    if f is None:  # the entry: launched piles, upwards from n_entry
        if not probes:
            return NextProbe(plan.n_entry, None)
        top = max(p.n for p in probes)
        return NextProbe(min(plan.n_max, top + plan.step_n * 2 ** (len(probes) - 1)), None)
    nf = probes[f].n
    a = _closing_arrest(probes, f)
    if a is not None:  # an arrest cut from f: one step from f, then halve below a step
        if nf - probes[a].n > plan.step_n:
            return NextProbe(nf - plan.step_n, f)
        return NextProbe((probes[a].n + nf) // 2, f)
    hint = _hint_arrest(probes, f)
    if hint is None:
        cut = max(plan.step_n, int(round(plan.coarse_fraction * nf)))
        return NextProbe(max(plan.n_min, nf - cut), f)
    if nf - probes[hint].n > BISECT_STEPS * plan.step_n:
        return NextProbe((probes[hint].n + nf) // 2, f)
    return NextProbe(max(plan.n_min, nf - plan.step_n, 1), f)


# ---- the result ---------------------------------------------------------------------------
@dataclass(frozen=True)
class StepResult:
    """h_stop of a chain in both heights (measured free surface and the paper's N-based one).

    ``kind``: ``value`` (midpoint +- half width), ``upper_bound`` (the lowest probe flows),
    ``no_entry`` (nothing flowed up to n_max: no h_stop) or ``pending``.
    """

    kind: Literal["value", "upper_bound", "no_entry", "pending"]
    h_stop_over_d: float
    half_width_over_d: float
    h_stop_nominal_over_d: float
    half_width_nominal_over_d: float


def result(probes: Sequence[StepProbe], plan: StepPlan) -> StepResult:
    """The chain's h_stop (:class:`StepResult`): the midpoint of the smallest flowing probe
    and the arrest cut from it; a chain stopped at ``max_probes`` with a closing arrest still
    gives its (wider) bracket."""
    nan = math.nan
    f = smallest_flowing(probes)
    if f is None:
        kind = "no_entry" if status(probes, plan) == "no_entry" else "pending"
        return StepResult(kind, nan, nan, nan, nan)
    a = _closing_arrest(probes, f)
    pf = probes[f]
    if a is None:
        if pf.n <= plan.n_min:
            return StepResult("upper_bound", pf.h_over_d, nan, pf.h_nominal_over_d, nan)
        return StepResult("pending", nan, nan, nan, nan)
    pa = probes[a]
    return StepResult("value", (pf.h_over_d + pa.h_over_d) / 2,
                      abs(pf.h_over_d - pa.h_over_d) / 2,
                      (pf.h_nominal_over_d + pa.h_nominal_over_d) / 2,
                      abs(pf.h_nominal_over_d - pa.h_nominal_over_d) / 2)


# ---- the verdict of one probe -------------------------------------------------------------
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
