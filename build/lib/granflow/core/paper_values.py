"""The fitted numbers Gaudel & Kiesgen de Richter (2019) report, typed once, with their source.

Each :class:`PaperValue` names the parameter as :mod:`granflow.analysis.fits` does, the condition it
was obtained under, the value, and where in the paper it is stated. Only values the paper
states are here (no derived ones such as δ/d = 1/κ). Values the paper gives as approximate
("≈", "≃", "about", "guide for the eyes") say so in ``note``.

Conditions are ``key=value`` items (keys are case-insensitive, numeric values are compared
as numbers); a bare word is a flag (``experiment``). The paper's are typed as strings,
``"theta=20, N=62500"``; a fit's condition is a :class:`Condition`, which carries its items
as numbers and is a string only for display. An empty condition applies to every run of the
paper's DEM simulations. See :func:`lookup`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Mapping


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return ""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return f"{float(value) + 0.0:.6g}" if isinstance(value, float) else str(int(value))
    return str(value)


class Condition(str):
    """The conditions of a fit: ordered items ``{key: number, text or True (a flag)}``.

    It is the display string ``"theta=20, N=62500, gamma=2.13"`` (numbers written with six
    significant digits, flags as bare words), and carries the items themselves in
    :attr:`items_` so that nothing parses the string back.
    """

    items_: dict[str, Any]

    def __new__(cls, items: Mapping[str, Any] | None = None, **more: Any) -> "Condition":
        its = {**(items or {}), **more}
        its = {k: (v.item() if hasattr(v, "item") else v) for k, v in its.items()
               if v is not None and v is not False}
        text = ", ".join(k if v is True else f"{k}={_text(v)}" for k, v in its.items())
        self = super().__new__(cls, text)
        self.items_ = its
        return self

    def get(self, key: str, default: Any = None) -> Any:
        """The item ``key`` (case-insensitive)."""
        low = {k.lower(): v for k, v in self.items_.items()}
        return low.get(key.lower(), default)

    @classmethod
    def parse(cls, text: str) -> "Condition":
        """A condition typed as text, ``"theta=20, N=62500"``: its text kept for display, its
        items parsed (:func:`parse_condition`)."""
        if isinstance(text, Condition):
            return text
        self = str.__new__(cls, text)
        self.items_ = parse_condition(text)
        return self

    @classmethod
    def shown_as(cls, text: str, items: Mapping[str, Any]) -> "Condition":
        """A condition with ``items`` displayed as ``text`` (read back from a file)."""
        self = str.__new__(cls, text)
        self.items_ = dict(items)
        return self

    def __reduce__(self):  # pickles (multiprocessing) keep the text and the items
        return (Condition.shown_as, (str(self), self.items_))

    def with_items(self, **more: Any) -> "Condition":
        """A copy with ``more`` items appended (or replaced)."""
        return Condition({**self.items_, **more})


@dataclass(frozen=True)
class PaperValue:
    """One number reported by the paper.

    Attributes
    ----------
    parameter : str
        Parameter name as returned by :mod:`granflow.analysis.fits`.
    condition : str
        Conditions of the value, e.g. ``"gamma=0"``; empty for all DEM runs.
    value : float
        The reported value.
    source : str
        Section / equation / figure where the paper states it.
    note : str
        Units, whether imposed or approximate.
    """

    parameter: str
    condition: str
    value: float
    source: str
    note: str = ""


PAPER_VALUES: tuple[PaperValue, ...] = (
    # Section 3.1, Eq. 1 fits of Fig. 3
    PaperValue("theta1_deg", "gamma=0", 20.92, "Sec. 3.1, Eq. 1 (Fig. 3)",
               "degrees; defines theta_c"),
    PaperValue("theta2_deg", "gamma=0", 33.56, "Sec. 3.1, Eq. 1 (Fig. 3)", "degrees"),
    PaperValue("L", "gamma=0", 4.73, "Sec. 3.1, Eq. 1 (Fig. 3)", "approximate (L ≈ 4.73)"),
    PaperValue("theta1_deg", "gamma=0.21", 20.47, "Sec. 3.1, Eq. 1 (Fig. 3)", "degrees"),
    PaperValue("theta2_deg", "gamma=0.21", 32.0, "Sec. 3.1, Eq. 1 (Fig. 3)", "degrees"),
    PaperValue("L", "gamma=0.21", 2.19, "Sec. 3.1, Eq. 1 (Fig. 3)", "approximate (L ≈ 2.19)"),
    PaperValue("theta1_deg", "experiment", 24.7, "Sec. 3.1 (Fig. 3 inset)",
               "experiments of Gaudel et al. [22], d/lambda = 1/3"),
    # Section 3.2.1, Eq. 2 (Fig. 4d)
    PaperValue("c3D", "", 0.009, "Sec. 3.2.1, Eq. 2 (Fig. 4d)",
               "per degree, with phi_max = 0.595 imposed"),
    PaperValue("phi_max", "", 0.595, "Sec. 3.2.1, Eq. 2", "imposed, not fitted"),
    # Section 3.2.1, Fig. 6
    PaperValue("Gamma_c", "theta/theta_c=1.05", 0.28, "Sec. 3.2.1, Fig. 6 caption", "DEM"),
    PaperValue("Gamma_c", "theta/theta_c=1.05, experiment", 1.48, "Sec. 3.2.1, Fig. 6 caption",
               "experiments of Gaudel et al. [22]"),
    # Section 3.2.2, Eqs. 5 and 6 (Fig. 7)
    PaperValue("beta_pouliquen", "", 0.136, "Sec. 3.2.2, Eq. 5", "Pouliquen's coefficient [1]"),
    # Eq. 6 writes h_stop_eff = h_stop_NV x d/lambda, but its 0.108 agrees with Pouliquen's
    # 0.136 (as the paper states) only on h/h_stop_NV: with d/lambda = 1/3 the same flows
    # would give beta_tilde ~ 0.136/3. The paper's c and beta_tilde are therefore set beside
    # the fits on h/h_stop_NV (condition hstop_eff=nv); see docs/explanation/observables.md.
    PaperValue("c_surface", "hstop_eff=nv", 0.18, "Sec. 3.2.2 (Fig. 7)",
               "v_s/sqrt(gh) = 0.18 (h/h_stop_eff - 1); read as h_stop_eff = h_stop_NV"),
    PaperValue("v_over_vs", "", 0.6, "Sec. 3.2.2 (Fig. 7 inset)", "approximate (v/v_s ≃ 0.6)"),
    PaperValue("beta_tilde", "hstop_eff=nv", 0.108, "Sec. 3.2.2, Eq. 6",
               "beta_tilde_simu = 0.18 x v/v_s; read as h_stop_eff = h_stop_NV"),
    PaperValue("beta_tilde", "experiment", 0.1, "Sec. 3.2.2, Eq. 6",
               "approximate (beta_tilde_exp ≃ 0.1), experiments [22]"),
    # Section 3.3.1, Fig. 8(d)
    PaperValue("phi_bulk", "theta=20", 0.59, "Sec. 3.3.1 (Fig. 8d)",
               "bulk <phi> in the vibration-driven regime, Gamma = 2.13-6.40"),
    # Section 3.3.2, Eq. 9 (Fig. 11)
    PaperValue("alpha", "theta=20", 1.33, "Sec. 3.3.2, Eq. 9 (Fig. 11)"),
    PaperValue("beta", "theta=20", 2.0 / 3.0, "Sec. 3.3.2, Eq. 9 (Fig. 11)", "beta = 2/3"),
    # Section 3.3.2, Eq. 12 (Fig. 13b)
    PaperValue("kappa", "theta=20, N=62500, gamma=2.13", 0.112, "Eq. 12, Fig. 13 caption"),
    PaperValue("gamma_vy", "theta=20, N=62500, gamma=2.13", 0.115, "Eq. 12, Fig. 13 caption",
               "v_y/sqrt(gd) = ±0.115 exp(-0.112 z/d)"),
    # Section 3.3.1, Fig. 10
    PaperValue("xi_exponent", "theta=20", -1.0, "Sec. 3.3.1, Fig. 10",
               "approximate: xi/d ∝ 1/Gamma (guide for the eyes)"),
)

#: fit parameters that estimate the same paper quantity under another name
ALIASES: dict[str, str] = {"beta_tilde_direct": "beta_tilde"}


def parse_condition(condition: str) -> dict[str, object]:
    """``"theta=20, N=62500"`` -> ``{"theta": 20.0, "n": 62500.0}``; bare words are flags.

    A :class:`Condition` gives its own items (keys lower-cased, numbers as floats, text
    lower-cased) without parsing its text.
    """
    if isinstance(condition, Condition):
        return {k.lower(): (True if v is True else float(v) if isinstance(v, (int, float))
                            else str(v).strip().lower()) for k, v in condition.items_.items()}
    items: dict[str, object] = {}
    for token in re.split(r"[,;\s]+", condition.strip()):
        if not token:
            continue
        key, sep, val = token.partition("=")
        key = key.strip().lower()
        if not sep:
            items[key] = True
            continue
        try:
            items[key] = float(val)
        except ValueError:
            items[key] = val.strip().lower()
    return items


def _same(a: object, b: object) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
    return a == b


def _applies(paper: dict[str, object], fit: dict[str, object]) -> bool:
    return all(k in fit and _same(v, fit[k]) for k, v in paper.items())


def lookup(parameter: str, condition: str = "",
           values: tuple[PaperValue, ...] = PAPER_VALUES) -> PaperValue | None:
    """The paper value to compare a fitted ``parameter`` under ``condition`` with, or None.

    A paper value applies when every item of its condition is present, with the same value,
    in ``condition`` (so an empty paper condition applies to all DEM runs, and
    ``"experiment"`` values only to conditions flagged ``experiment``). Among the applicable
    values the most specific (most condition items) wins. ``ALIASES`` map fit parameters to
    the paper's name.
    """
    name = ALIASES.get(parameter, parameter)
    fit = parse_condition(condition)
    best: PaperValue | None = None
    best_size = -1
    for pv in values:
        if pv.parameter != name:
            continue
        paper = parse_condition(pv.condition)
        if _applies(paper, fit) and len(paper) > best_size:
            best, best_size = pv, len(paper)
    return best


def _value(parameter: str, condition: str = "") -> float:
    pv = lookup(parameter, condition)
    if pv is None:
        raise KeyError(f"no paper value of {parameter!r} under {condition!r}")
    return pv.value


#: phi_max imposed in Eq. 2 (Section 3.2.1)
PHI_MAX = _value("phi_max")
#: Eq. 9 as the paper states it (Fig. 11): shear rate sqrt(d/g) = ALPHA (T/gd)^BETA
EQ9_ALPHA, EQ9_BETA = _value("alpha", "theta=20"), _value("beta", "theta=20")

# The paper's choices of runs (Table 2's N, Gamma, theta, lambda/d) that the fits and the
# figures follow; a run without the very scene falls back to the nearest one.
#: d/lambda = 1/3 of the paper's flow rule (theta_c) and most of its runs
LAMBDA_OVER_D = 3.0
#: Gamma_c is read at theta/theta_c = 1.05 (Fig. 6)
THETA_C_RATIO = 1.05
#: Fig. 10 leaves out the thinnest pile (confinement effects)
XI_EXCLUDED_N = (37500,)
#: Fig. 4(a, b) shows N = 112500; Fig. 4(c) phi(z) at theta = 28 deg for Gamma = 0 and 0.21
FIG4_N, FIG4C_THETA, FIG4C_GAMMAS = 112500, 28.0, (0.0, 0.21)
#: Fig. 3 draws the flow rule at Gamma = 0 and 0.21
FIG3_GAMMAS = (0.0, 0.21)
#: Fig. 13: v_y of N = 62500 at Gamma = 2.13
FIG13_N, FIG13_GAMMA = 62500, 2.13
#: the tilt (degrees) of the paper's vibration-driven runs (Figs. 8-13)
VIBRATION_THETA = 20.0
