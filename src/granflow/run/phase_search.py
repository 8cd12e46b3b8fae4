"""Bisection in Gamma for the vibration-driven boundary Gamma_a(theta) of a pile of fixed height.

The paper's Fig. 1 is a sketch: below theta_c "no flow is possible without a minimum
acceleration of vibrations Gamma_a". This module is the pure state machine that measures it
for one (h, theta, protocol, seed): which Gamma to probe next, where the boundary is, when the
search is over. It runs no simulation; :mod:`granflow.run.phase` runs each probe with the
verdict of the h_stop probes (:func:`granflow.run.hstop_search.classify_probe`).

Protocols (each probe a run of at most ``hstop.probe_time`` classified flowing, arrested or
undecided):

* ``"rest"`` (Gamma_start): the first probe is a pile settled and tilted to theta without
  vibration (Gamma = 0). If it flows, the pile needs no vibration at this (h, theta): the
  result is ``"zero"`` (Gamma_a = 0, gravity-driven). Every later probe raises Gamma on the
  arrested pile (:func:`source_gamma`: the state of the largest Gamma seen arrested).
* ``"flow"`` (Gamma_stop): the first probe is a flowing pile at ``gamma_max``. If it arrests,
  the result is a lower bound (Gamma_a > gamma_max). Every later probe lowers Gamma on the
  flowing pile (the state of the smallest Gamma seen flowing).

The search (Gamma in [gamma_min, gamma_max], 0 < gamma_min < gamma_max): ``gamma_arrest`` is
the largest Gamma in the range seen arrested, ``gamma_flow`` the smallest seen flowing (each
None until seen; an unseen end stands for its range end). The next Gamma is the geometric
midpoint of the widest (in log Gamma) gap between the ends and the undecided probes that is
still wider than the tolerance; when no gap is, and an end is still unseen, that range end
itself (flowing at ``gamma_min``: Gamma_a < gamma_min, an upper bound; arrested at
``gamma_max``: Gamma_a > gamma_max, a lower bound). The search converges when

    gamma_flow - gamma_arrest <= tolerance * (gamma_flow + gamma_arrest) / 2,

and the result is Gamma_a = (gamma_flow + gamma_arrest) / 2 +- (gamma_flow - gamma_arrest) / 2.
An undecided probe (still decelerating at the probe's time limit) moves neither end, as in
:mod:`granflow.run.hstop`; the search ends ``"stalled"`` when no gap wider than the tolerance
is left and nothing else can be probed.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Literal, Mapping

Protocol = Literal["rest", "flow"]
PROTOCOLS: tuple[str, ...] = ("rest", "flow")
Status = Literal["probing", "converged", "zero", "below_range", "above_range", "stalled",
                 "undecided"]
#: the format tag of a Gamma bracket's JSON
JSON_FORMAT = "granflow.phase.bracket/1"


class GammaBracketError(ValueError):
    """A probe or bracket inconsistent with the search; the message names the values."""


@dataclass(frozen=True)
class GammaProbe:
    """One finished probe: Gamma, outcome (``decided = False``: undecided at the time limit,
    ``flowing`` then meaningless)."""

    gamma: float
    flowing: bool
    decided: bool = True


@dataclass(frozen=True)
class GammaBracket:
    """State of one Gamma search. The ends are derived from ``history`` (every probe)."""

    protocol: str
    gamma_min: float
    gamma_max: float
    history: tuple[GammaProbe, ...] = field(default=())

    def __post_init__(self) -> None:
        if self.protocol not in PROTOCOLS:
            raise GammaBracketError(f"protocol = {self.protocol!r}: allowed {PROTOCOLS}")
        if not (math.isfinite(self.gamma_min) and math.isfinite(self.gamma_max)
                and 0 < self.gamma_min < self.gamma_max):
            raise GammaBracketError(f"need 0 < gamma_min < gamma_max; got gamma_min = "
                                    f"{self.gamma_min!r}, gamma_max = {self.gamma_max!r}")
        object.__setattr__(self, "history", tuple(self.history))
        lo, hi = self.gamma_arrest, self.gamma_flow
        if lo is not None and hi is not None and not lo < hi:
            raise GammaBracketError(f"arrested at Gamma = {lo:g} but flowing at the smaller "
                                    f"Gamma = {hi:g}")

    # ---- the probes ----------------------------------------------------------------------
    @property
    def start(self) -> GammaProbe | None:
        """The first probe (Gamma = 0 from rest, gamma_max from flow), None before it."""
        return self.history[0] if self.history else None

    def _in_range(self) -> list[GammaProbe]:
        """Decided probes inside [gamma_min, gamma_max] (the rest start at 0 is not)."""
        return [p for p in self.history if p.decided and
                self.gamma_min * (1 - 1e-12) <= p.gamma <= self.gamma_max * (1 + 1e-12)]

    @property
    def gamma_flow(self) -> float | None:
        """The smallest Gamma in the range seen flowing."""
        g = [p.gamma for p in self._in_range() if p.flowing]
        return min(g) if g else None

    @property
    def gamma_arrest(self) -> float | None:
        """The largest Gamma in the range seen arrested."""
        g = [p.gamma for p in self._in_range() if not p.flowing]
        return max(g) if g else None

    @property
    def undecided(self) -> tuple[float, ...]:
        return tuple(sorted({p.gamma for p in self.history if not p.decided}))

    def probed(self, gamma: float) -> bool:
        return any(_same(p.gamma, gamma) for p in self.history)


def _same(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(abs(a), abs(b), 1e-300)


def start(protocol: str, gamma_min: float, gamma_max: float) -> GammaBracket:
    """Empty bracket of a search over [gamma_min, gamma_max]."""
    return GammaBracket(protocol=protocol, gamma_min=float(gamma_min),
                        gamma_max=float(gamma_max))


def start_gamma(bracket: GammaBracket) -> float:
    """Gamma of the first probe: 0 (a settled pile) from rest, gamma_max from flow."""
    return 0.0 if bracket.protocol == "rest" else bracket.gamma_max


def within(lo: float, hi: float, tolerance: float) -> bool:
    """Whether the bracket [lo, hi] is at most ``tolerance`` of its midpoint wide."""
    if not tolerance > 0:
        raise ValueError(f"tolerance = {tolerance!r} must be > 0")
    return hi - lo <= tolerance * (hi + lo) / 2 * (1 + 1e-12)


def converged(bracket: GammaBracket, tolerance: float) -> bool:
    lo, hi = bracket.gamma_arrest, bracket.gamma_flow
    return lo is not None and hi is not None and within(lo, hi, tolerance)


def _next(bracket: GammaBracket, tolerance: float) -> float | None:
    """The next Gamma, or None when nothing is left to probe (see the module docstring)."""
    first = bracket.start
    if first is None:
        return start_gamma(bracket)
    if not first.decided:
        return None
    if bracket.protocol == "rest" and first.flowing:
        return None
    if bracket.protocol == "flow" and not first.flowing:
        return None
    lo, hi = bracket.gamma_arrest, bracket.gamma_flow
    if (lo is not None and _same(lo, bracket.gamma_max)) or \
            (hi is not None and _same(hi, bracket.gamma_min)):
        return None
    a_end = lo if lo is not None else bracket.gamma_min
    b_end = hi if hi is not None else bracket.gamma_max
    points = [a_end] + [g for g in bracket.undecided if a_end < g < b_end] + [b_end]
    gaps = [(math.log(b / a), a, b) for a, b in zip(points[:-1], points[1:])
            if not within(a, b, tolerance)]
    if gaps:
        _, a, b = max(gaps)
        return math.sqrt(a * b)
    if lo is None and not bracket.probed(bracket.gamma_min):
        return bracket.gamma_min
    if hi is None and not bracket.probed(bracket.gamma_max):
        return bracket.gamma_max
    return None


def next_gamma(bracket: GammaBracket, tolerance: float) -> float:
    """Gamma of the next probe; :class:`GammaBracketError` when the search is over."""
    g = _next(bracket, tolerance)
    if g is None or status(bracket, tolerance) != "probing":
        raise GammaBracketError(f"the search is over ({status(bracket, tolerance)}): no next "
                                "probe")
    return g


def status(bracket: GammaBracket, tolerance: float) -> Status:
    """``probing``, ``converged``, ``zero`` (the rest start flowed), ``below_range``
    (flowing at gamma_min), ``above_range`` (arrested at gamma_max, or the flow start
    arrested), ``undecided`` (the start probe undecided) or ``stalled``."""
    first = bracket.start
    if first is None:
        return "probing"
    if not first.decided:
        return "undecided"
    if bracket.protocol == "rest" and first.flowing:
        return "zero"
    if bracket.protocol == "flow" and not first.flowing:
        return "above_range"
    if converged(bracket, tolerance):
        return "converged"
    lo, hi = bracket.gamma_arrest, bracket.gamma_flow
    if hi is not None and _same(hi, bracket.gamma_min):
        return "below_range"
    if lo is not None and _same(lo, bracket.gamma_max):
        return "above_range"
    return "probing" if _next(bracket, tolerance) is not None else "stalled"


def update(bracket: GammaBracket, gamma: float, flowing: bool, decided: bool = True,
           tolerance: float | None = None) -> GammaBracket:
    """The bracket after a probe at ``gamma``. Refuses a repeated probe, a probe outside the
    gap still searched and (with ``tolerance``) a probe other than :func:`next_gamma`'s."""
    gamma = float(gamma)
    if not math.isfinite(gamma) or gamma < 0:
        raise GammaBracketError(f"gamma = {gamma!r} must be finite and >= 0")
    if tolerance is not None:
        expected = next_gamma(bracket, tolerance)
        if not _same(gamma, expected):
            raise GammaBracketError(f"probe at Gamma = {gamma:g}; the search asks for "
                                    f"{expected:g}")
    if bracket.probed(gamma):
        raise GammaBracketError(f"Gamma = {gamma:g} was probed already")
    if bracket.history:
        lo, hi = bracket.gamma_arrest, bracket.gamma_flow
        low = lo if lo is not None else bracket.gamma_min
        high = hi if hi is not None else bracket.gamma_max
        inside = (low < gamma < high or (lo is None and _same(gamma, low))
                  or (hi is None and _same(gamma, high)))
        if not inside:
            raise GammaBracketError(f"Gamma = {gamma:g} outside [{low:g}, {high:g}], the gap "
                                    "still searched")
    probe = GammaProbe(gamma=gamma, flowing=bool(flowing) and bool(decided),
                       decided=bool(decided))
    return dataclasses.replace(bracket, history=bracket.history + (probe,))


def source_gamma(bracket: GammaBracket) -> float | None:
    """Gamma of the probe whose last state the next probe continues from: the largest Gamma
    seen arrested (the rest start included) from rest, the smallest seen flowing from flow;
    None before the first probe (a fresh pile)."""
    if not bracket.history:
        return None
    if bracket.protocol == "rest":
        g = [p.gamma for p in bracket.history if p.decided and not p.flowing]
    else:
        g = [p.gamma for p in bracket.history if p.decided and p.flowing]
    if not g:
        return None
    return max(g) if bracket.protocol == "rest" else min(g)


# ---- result -----------------------------------------------------------------------------
@dataclass(frozen=True)
class GammaResult:
    """Gamma_a of a search. ``kind``: ``value`` (gamma +- half_width), ``zero`` (flows
    without vibration), ``upper_bound`` (Gamma_a < gamma_hi), ``lower_bound``
    (Gamma_a > gamma_lo), ``undecided`` or ``pending`` (bracket so far in gamma_lo, gamma_hi)."""

    kind: Literal["value", "zero", "upper_bound", "lower_bound", "undecided", "pending"]
    gamma: float
    half_width: float
    #: the bracket's ends: the largest Gamma seen arrested and the smallest seen flowing
    gamma_lo: float
    gamma_hi: float
    n_probes: int
    n_undecided: int


def result(bracket: GammaBracket, tolerance: float) -> GammaResult:
    lo, hi = bracket.gamma_arrest, bracket.gamma_flow
    nan = math.nan
    lo_v = nan if lo is None else lo
    hi_v = nan if hi is None else hi
    n, n_und = len(bracket.history), len(bracket.undecided)
    st = status(bracket, tolerance)
    if st == "zero":
        return GammaResult("zero", 0.0, 0.0, 0.0, 0.0, n, n_und)
    if st == "undecided":
        return GammaResult("undecided", nan, nan, nan, nan, n, n_und)
    if lo is not None and hi is not None:
        kind = "value" if st == "converged" else "pending"
        return GammaResult(kind, (lo + hi) / 2, (hi - lo) / 2, lo, hi, n, n_und)
    if st == "below_range" or (st == "stalled" and hi is not None):
        return GammaResult("upper_bound", hi_v, nan, nan, hi_v, n, n_und)
    if st == "above_range":
        g = lo_v if lo is not None else bracket.gamma_max
        return GammaResult("lower_bound", g, nan, g, nan, n, n_und)
    return GammaResult("pending", nan, nan, lo_v, hi_v, n, n_und)


def search(verdict: Callable[[float], tuple[bool, bool]], protocol: str, gamma_min: float,
           gamma_max: float, tolerance: float, max_probes: int) -> GammaBracket:
    """Run a whole search with ``verdict(gamma) -> (flowing, decided)`` (a stand-in for the
    probes: tests, and the estimate of how many probes a search takes)."""
    bracket = start(protocol, gamma_min, gamma_max)
    while len(bracket.history) < max_probes and status(bracket, tolerance) == "probing":
        g = next_gamma(bracket, tolerance)
        flowing, decided = verdict(g)
        bracket = update(bracket, g, flowing, decided)
    return bracket


def expected_probes(gamma_min: float, gamma_max: float, tolerance: float) -> int:
    """Probes of a search whose boundary lies inside the range, away from its ends: the
    start probe and the log-Gamma bisections down to the tolerance."""
    r = (1 + tolerance / 2) / (1 - tolerance / 2) if tolerance < 2 else math.inf
    width = math.log(gamma_max / gamma_min)
    k = 0 if r == math.inf else max(0, math.ceil(math.log2(width / math.log(r)) - 1e-12))
    return 1 + k


# ---- JSON -------------------------------------------------------------------------------
def to_dict(bracket: GammaBracket) -> dict[str, Any]:
    data = dataclasses.asdict(bracket)
    data["history"] = [dataclasses.asdict(p) for p in bracket.history]
    return {"format": JSON_FORMAT, **data}


def to_json(bracket: GammaBracket) -> str:
    return json.dumps(to_dict(bracket), indent=1, sort_keys=True)


def from_dict(data: Mapping[str, Any]) -> GammaBracket:
    data = dict(data)
    fmt = data.pop("format", None)
    if fmt != JSON_FORMAT:
        raise GammaBracketError(f"format = {fmt!r}; expected {JSON_FORMAT!r}")
    history = tuple(GammaProbe(gamma=float(p["gamma"]), flowing=bool(p["flowing"]),
                               decided=bool(p.get("decided", True)))
                    for p in data.pop("history", []))
    return GammaBracket(protocol=str(data["protocol"]), gamma_min=float(data["gamma_min"]),
                        gamma_max=float(data["gamma_max"]), history=history)


def from_json(text: str) -> GammaBracket:
    return from_dict(json.loads(text))
