"""The registry of the paper's laws: each law declared once.

A :class:`Law` says which fit it is (``key``, the ``extra["key"]`` of its FitResults and the
``law`` coordinate of the fits Dataset), the paper's equation or figure, its parameters (names,
units, symbols: :data:`PARAMETERS`), the rule that picks the points it is fitted on, and how
it is shown (the curve and the legend a figure draws). The paper's values of its parameters
live in :mod:`granflow.core.paper_values` (:meth:`Law.paper_values`).

The registry drives:

* the fit functions of :mod:`granflow.analysis.fits` (name and parameters of a failed fit),
* :mod:`granflow.analysis.sweep_fits` (names, parameters and units of every fit; a law
  registered with an ``analyse`` rule is fitted by :func:`~granflow.analysis.sweep_fits.analyse`
  after the paper's laws, and so appears in the fits Dataset, ``fits.csv`` and the report),
* the figures' legends (:meth:`Law.legend`) and, for a registered law not drawn in one of the
  paper's figures, a figure of its own (:func:`granflow.present.figures.registry.law_figure`).

Register a new law with :func:`register` (one entry; :func:`unregister` removes it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from granflow.core import paper_values as paper
from granflow.core.paper_values import ALIASES, PAPER_VALUES, PaperValue

__all__ = ["Band", "Parameter", "Law", "PARAMETERS", "LAWS", "law", "register", "unregister",
           "parameter_units", "axis_label", "band_of", "verdict", "flow_rule_hstop",
           "bagnold_profile", "exponential_profile", "exponential_profile_slip", "FLOWING_V_OVER_SQRT_GD",
           "THETA_C_RATIO_TOL", "VY_CLEAR_FACTOR"]

#: a gravity scene enters Eqs. 5-6 only if its mean v / sqrt(gd) reaches this (the h_stop
#: probes' arrest threshold)
FLOWING_V_OVER_SQRT_GD = 0.01
#: Γc is read at the tested angle nearest θ/θc = paper.THETA_C_RATIO, if within this
THETA_C_RATIO_TOL = 0.025
#: Eq. 12 is fitted where the v_y envelope stands clear of this many times its noise floor
VY_CLEAR_FACTOR = 3.0


@dataclass(frozen=True)
class Band:
    """How close to the paper's value a fitted value must be to be called "in band".

    ``|value − paper| <= width`` (absolute, in the parameter's units) or, when ``relative``,
    ``<= width × |paper|``. Declared once per parameter (:attr:`Parameter.band`); fits.csv,
    fits.nc, the headline and the ladder quote it from here.
    """

    width: float
    relative: bool = True

    def half_width(self, paper_value: float) -> float:
        return self.width * abs(paper_value) if self.relative else self.width

    def limits(self, paper_value: float) -> tuple[float, float]:
        w = self.half_width(paper_value)
        return paper_value - w, paper_value + w

    def contains(self, value: float, paper_value: float) -> bool:
        """``value`` lies in the band around ``paper_value`` (False for a NaN)."""
        if not (math.isfinite(value) and math.isfinite(paper_value)):
            return False
        return abs(value - paper_value) <= self.half_width(paper_value) * (1 + 1e-12)

    def text(self, units: str = "1") -> str:
        """``"±25 %"`` or ``"±1°"`` (``"±0.1"`` for a pure number, ``"±2 s"`` with units)."""
        if self.relative:
            return f"±{100 * self.width:g} %"
        return f"±{self.width:g}" + {"1": "", "degree": "°"}.get(units, f" {units}")


@dataclass(frozen=True)
class Parameter:
    """A fitted parameter.

    Attributes
    ----------
    name : str
        Name in FitResult.params, fits.csv and the fits Dataset (unique across laws).
    units : str
        UDUNITS units of its value ("degree" for angles, "1" for numbers in the paper's
        scales).
    meaning : str
        What a dimensionless value is measured in.
    symbol : str
        How a legend writes it.
    digits : int
        Decimals a legend shows.
    band : Band, optional
        The agreement with the paper's value called "in band" (None: no paper value).
    """

    name: str
    units: str = "1"
    meaning: str = "dimensionless number"
    symbol: str = ""
    digits: int = 3
    band: Band | None = None

    @property
    def label(self) -> str:
        return self.symbol or self.name


def _p(name: str, units: str = "1", meaning: str = "dimensionless number", symbol: str = "",
       digits: int = 3, band: Band | None = None) -> Parameter:
    return Parameter(name, units, meaning, symbol, digits, band)


# The bands are granflow's choice, one per parameter the paper gives a value of: 25 % for
# coefficients and lengths (the paper's own DEM-to-experiment gaps, e.g. β̃ 0.108 against
# 0.1, are within it), 1° and 2° for the flow-rule angles (θ1 of the experiments is 3.8°
# above the DEM's), 0.2 on the ξ exponent (the paper's 1/Γ is "a guide for the eyes"),
# 0.1 on Eq. 9's β, 0.01 on a packing fraction and 0.05 on <v/v_s> (≃ 0.6).
_REL = Band(0.25)


_D = "length in bead diameters d"
_V = "velocity in units of sqrt(g d)"

#: every fitted parameter, once (several laws may share one, e.g. the power law's exponent)
PARAMETERS: dict[str, Parameter] = {p.name: p for p in (
    _p("theta1_deg", "degree", "angle", "θ1", 2, Band(1.0, False)),
    _p("theta2_deg", "degree", "angle", "θ2", 2, Band(2.0, False)),
    _p("L", "1", "length in bead diameters d (Eq. 1)", "L", 2, _REL),
    _p("c3D", "1/degree", "per degree of tilt (Eq. 2)", "c3D", 4, _REL),
    _p("phi_bulk", "1", "volume fraction", "<φ>", 3, Band(0.01, False)),
    _p("a_bagnold", "1", "sqrt(g d) / d^(3/2) (Eq. 4, z in d)", "a", 4),
    _p("b_linear", "1", "shear rate in units of sqrt(g/d)", "b", 4),
    _p("v0_linear", "1", _V, "v0", 3),
    _p("r2_bagnold", "1", "coefficient of determination", "R² Bagnold", 3),
    _p("r2_linear", "1", "coefficient of determination", "R² linear", 3),
    _p("beta_pouliquen", symbol="β", digits=3, band=_REL),
    _p("c_surface", symbol="c", digits=3, band=_REL),
    _p("v_over_vs", symbol="<v/v_s>", digits=3, band=Band(0.05, False)),
    _p("beta_tilde", symbol="β̃", digits=3, band=_REL),
    _p("beta_tilde_direct", symbol="β̃ (direct)", digits=3, band=_REL),
    _p("h0_over_d", "1", _D, "h0/d", 2),
    _p("Gamma_c", "1", "relative acceleration a omega^2 / g", "Γc", 3, _REL),
    _p("vs_over_sqrt_gd", "1", _V, "v_s/√(gd)", 3), _p("xi_over_d", "1", _D, "ξ/d", 2),
    _p("v0_slip_over_sqrt_gd", "1", _V, "v0/√(gd)", 3),
    _p("vs_slip_over_sqrt_gd", "1", _V, "v_s/√(gd)", 3),
    _p("xi_slip_over_d", "1", _D, "ξ/d", 2),
    _p("xi_prefactor", symbol="a", digits=2),
    _p("xi_exponent", symbol="exponent", digits=2, band=Band(0.2, False)),
    _p("alpha", symbol="α", digits=2, band=_REL),
    _p("beta", symbol="β", digits=3, band=Band(0.1, False)),
    _p("T0_over_Tmax", "1", "temperature relative to its largest value", "A", 3),
    _p("ell_over_d", "1", _D, "ℓ/d", 2),
    _p("gamma_vy", "1", "velocity in units of sqrt(g d) (Eq. 12)", "γ", 3, _REL),
    _p("kappa", "1", "inverse length in 1/d (Eq. 12, exp(-kappa z/d))", "κ", 3, _REL),
    _p("delta_over_d", "1", _D, "δ/d", 2),
)}


def band_of(parameter: str) -> Band | None:
    """The band of a parameter (of the paper quantity it estimates, :data:`ALIASES`)."""
    par = PARAMETERS.get(parameter) or PARAMETERS.get(ALIASES.get(parameter, parameter))
    return par.band if par is not None else None


def verdict(parameter: str, value: float, paper_value: float, converged: bool = True,
            why: str = "") -> str:
    """"in band" / "out of band" / "failed: <why>" / "not applicable" (the study's grid
    cannot make the fit, :data:`GRID_LIMITED`) / "" (no paper value or no band).

    A failed fit is "failed: <why>" whether or not the paper gives a value: the paper's
    value is never set beside a failed fit as if it were a comparison.
    """
    if not converged and why.startswith(GRID_LIMITED):
        return "not applicable"
    if not converged:
        return f"failed: {why or 'no reason given'}"
    band = band_of(parameter)
    if band is None or not math.isfinite(paper_value):
        return ""
    return "in band" if band.contains(value, paper_value) else "out of band"


def axis_label(name: str) -> str:
    """A parameter as an axis names it: its symbol and its units, e.g. ``"θ1 (°)"``,
    ``"c3D (1/°)"``, ``"ξ/d (length in d)"``, ``"β̃ (dimensionless)"``."""
    units, meaning = parameter_units(name)
    par = PARAMETERS.get(name)
    symbol = par.label if par is not None else name
    if units == "degree":
        return f"{symbol} (°)"
    if units == "1/degree":
        return f"{symbol} (1/°)"
    if units != "1":
        return f"{symbol} ({units})"
    for start, text in (("length in bead diameters", "length in d"),
                        ("velocity in units of sqrt(g d)", "velocity in √(gd)"),
                        ("inverse length in 1/d", "1/d")):
        if meaning.startswith(start):
            return f"{symbol} ({text})"
    if meaning == "dimensionless number":
        return f"{symbol} (dimensionless)"
    return f"{symbol} ({meaning.split(' (')[0]})"


def parameter_units(name: str) -> tuple[str, str]:
    """UDUNITS units of a parameter and what a "1" means: the registry's, or for a name it
    does not know (a derived quantity such as ``theta_c_deg``) from the name: ``*_deg``
    degrees, ``*_over_d`` bead diameters, ``*_over_sqrt_gd`` sqrt(g d), else a pure number."""
    if name in PARAMETERS:
        return PARAMETERS[name].units, PARAMETERS[name].meaning
    if name.endswith("_deg"):
        return "degree", "angle"
    for tail, meaning in (("_over_sqrt_gd", _V),
                          ("_over_Tmax", "temperature relative to its largest value"),
                          ("_over_beta_d", "length in units of beta d"), ("_over_d", _D)):
        if name.endswith(tail):
            return "1", meaning
    return "1", "dimensionless number"


# ---------------------------------------------------------------------------- the equations
def _values(x: Any) -> np.ndarray:
    return np.asarray(getattr(x, "values", x), dtype=float)


def flow_rule_hstop(theta_deg: Any, theta1_deg: float, theta2_deg: float, L: float) -> np.ndarray:
    """Deposit height h_stop/d at angle theta (degrees), Eq. 1 solved for h_stop.

    h_stop/d = L ln[(tan θ2 − tan θ1)/(tan θ − tan θ1)]; NaN for θ <= θ1 (h_stop diverges).
    """
    t = np.tan(np.radians(_values(theta_deg)))
    t1, t2 = np.tan(np.radians(theta1_deg)), np.tan(np.radians(theta2_deg))
    with np.errstate(all="ignore"):
        return np.where(t > t1, L * np.log((t2 - t1) / (t - t1)), np.nan)


def bagnold_profile(z: Any, a: float, h: float) -> np.ndarray:
    """Bagnold velocity profile, Eq. 4: v(z) = a [h^{3/2} − (h − z)^{3/2}].

    Above the free surface (z > h) the profile is continued flat, v = a h^{3/2}.
    """
    return a * (h**1.5 - np.clip(h - _values(z), 0.0, None) ** 1.5)


def exponential_profile(z_over_d: Any, vs_over_sqrt_gd: float, xi_over_d: float,
                        H_over_d: float) -> np.ndarray:
    """Exponential velocity profile of Eq. 7 (Staron et al.), in units of sqrt(gd).

    v(z)/sqrt(gd) = (v_s/sqrt(gd)) / (1 − exp(−H/ξ)) [1 − exp(−z/ξ)], so v(H) = v_s.
    """
    z = _values(z_over_d)
    return vs_over_sqrt_gd * -np.expm1(-z / xi_over_d) / -np.expm1(-H_over_d / xi_over_d)


def exponential_profile_slip(z_over_d: Any, v0_over_sqrt_gd: float, vs_over_sqrt_gd: float,
                             xi_over_d: float, H_over_d: float) -> np.ndarray:
    """Eq. 7 with a slip velocity v0 at the bed: v = v0 + (v_s − v0) (1 − e^{−z/ξ})/(1 − e^{−H/ξ}).

    v0 = 0 is the paper's Eq. 7; v(H) = v_s either way.
    """
    z = _values(z_over_d)
    return v0_over_sqrt_gd + (vs_over_sqrt_gd - v0_over_sqrt_gd) * (
        -np.expm1(-z / xi_over_d) / -np.expm1(-H_over_d / xi_over_d))


# ---------------------------------------------------------------------------- the law
@dataclass(frozen=True)
class Law:
    """One law of the paper (or one added to the registry).

    Attributes
    ----------
    key : str
        Identifier: ``extra["key"]`` of its fits, ``law`` coordinate of the fits Dataset.
    equation : str
        Where the paper states it ("Eq. 1", "Fig. 6").
    name : str
        Name of its FitResults (fits.nc ``fit_name``).
    description : str
        What the fit is, one line.
    parameters : tuple of str or Parameter
        Its parameters in the order of fits.csv: names of :data:`PARAMETERS`, or new
        :class:`Parameter` declarations (added to :data:`PARAMETERS` when the law is
        registered; stored here by name).
    fit_range : str
        Which points enter the fit.
    figure : str
        The figure that draws it ("" for none).
    formula : str
        The fitted curve as a legend writes it, a ``str.format`` template on the
        parameters (e.g. ``"±{gamma_vy:.3f} exp(−{kappa:.3f} z/d)"``); "" for the generic
        legend of :meth:`legend`.
    model : callable, optional
        y = model(x, **parameters): the curve a generic figure draws.
    x_range : (float, float)
        Range of x a generic figure draws the curve on.
    z_margins_d : (float, float), optional
        For a law fitted on profile bins: the margins (in d) kept clear of the bed and of
        the free surface h, the bins ``bed <= z/d <= h/d - surface``.
    headline : tuple of str
        Its parameters shown in the README's headline table.
    headline_condition : tuple of (str, str)
        Condition items a fit must have to be shown there (e.g. ``(("T", "total"),)``: a
        law whose rows repeat one number is listed once).
    analyse : callable, optional
        ``analyse(sweep, hstop, pairs) -> list of (condition, FitResult)``: a law not among
        the paper's (whose rules live in :mod:`granflow.analysis.sweep_fits`) is fitted by
        this rule, after the paper's laws (``pairs``: the fits so far).
    """

    key: str
    equation: str
    name: str
    description: str
    parameters: tuple[str | Parameter, ...]
    fit_range: str = ""
    figure: str = ""
    formula: str = ""
    model: Callable[..., Any] | None = None
    x_range: tuple[float, float] = (0.0, 1.0)
    z_margins_d: tuple[float, float] | None = None
    headline: tuple[str, ...] = ()
    headline_condition: tuple[tuple[str, str], ...] = ()
    analyse: Callable[..., list] | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        new = {p.name: p for p in self.parameters if isinstance(p, Parameter)}
        clash = [n for n, p in new.items() if n in PARAMETERS and PARAMETERS[n] != p]
        if clash:
            raise ValueError(f"law {self.key!r}: parameter(s) {clash} already declared "
                             "differently in laws.PARAMETERS")
        object.__setattr__(self, "_new_parameters", new)
        object.__setattr__(self, "parameters", tuple(p.name if isinstance(p, Parameter)
                                                     else p for p in self.parameters))
        unknown = [p for p in self.parameters if p not in PARAMETERS and p not in new]
        if unknown:
            raise ValueError(f"law {self.key!r}: parameter(s) {unknown} not in "
                             f"laws.PARAMETERS; known: {', '.join(PARAMETERS)}")

    @property
    def params(self) -> list[str]:
        return list(self.parameters)

    def paper_values(self) -> list[PaperValue]:
        """The values the paper reports for this law's parameters (any condition)."""
        names = {ALIASES.get(p, p) for p in self.parameters}
        return [pv for pv in PAPER_VALUES if pv.parameter in names]

    def legend(self, fit: Any, tag: str = "", parameters: Sequence[str] | None = None,
               std: bool = True, sep: str = ", ") -> str:
        """Legend of a converged fit: ``"<equation>[, tag]: θ1 = 20.92 ± 0.04°, ..."``, or
        :attr:`formula` filled in when the law has one."""
        values = {p: fit.value(p) for p in fit.params}
        values.update({f"{p}_std": fit.std(p) for p in fit.params})
        if self.formula and parameters is None:
            return self.formula.format(**values)
        items = []
        for name in (parameters or self.parameters):
            par = PARAMETERS[name]
            unit = "°" if par.units == "degree" else ""
            text = f"{par.label} = {values[name]:.{par.digits}f}"
            if std and math.isfinite(fit.std(name)):
                text += f" ± {fit.std(name):.{par.digits}f}"
            items.append(text + unit)
        head = self.equation + (f", {tag}" if tag else "")
        return f"{head}: " + sep.join(items)


LAWS: dict[str, Law] = {}


def register(new: Law) -> Law:
    """Add ``new`` to the registry (its key must be new)."""
    if new.key in LAWS:
        raise ValueError(f"law {new.key!r} is already registered")
    PARAMETERS.update(getattr(new, "_new_parameters", {}))
    LAWS[new.key] = new
    return new


def unregister(key: str) -> None:
    """Remove a law (a throwaway law of a test) and the parameters it declared."""
    if key in _PAPER_KEYS:
        raise ValueError(f"law {key!r} is one of the paper's: it stays registered")
    gone = LAWS.pop(key, None)
    if gone is None:
        return
    used = {p for lw in LAWS.values() for p in lw.parameters}
    for name in getattr(gone, "_new_parameters", {}):
        if name not in used:
            PARAMETERS.pop(name, None)


def law(key: str) -> Law:
    """The registered law ``key``."""
    try:
        return LAWS[key]
    except KeyError:
        raise KeyError(f"no law {key!r} in the registry; known: {', '.join(LAWS)}") from None


_PROFILE = "bins 0 < z <= h (h: the measured free surface)"
#: the bulk of Eqs. 9 and 10, away from the bed and the free surface ("except close to the
#: boundaries"): 1 d <= z <= h - 2 d
BULK_FIT_MARGINS_D = (1.0, 2.0)
_BULK = f"bulk bins {BULK_FIT_MARGINS_D[0]:g} d <= z <= h - {BULK_FIT_MARGINS_D[1]:g} d"
_FROUDE = (f"steady gravity scenes that flow (v/sqrt(gd) >= {FLOWING_V_OVER_SQRT_GD:g}) with "
           "h > h_stop_NV(theta)")

for _law in (
    Law("eq1", "Eq. 1", "Eq. 1 flow rule", "Eq. 1 flow rule per (Gamma, lambda/d), from h_stop",
        ("theta1_deg", "theta2_deg", "L"),
        "h_stop cases of kind 'value' per (Gamma, lambda/d), h_stop > 0", "fig03",
        model=flow_rule_hstop, headline=("theta1_deg", "theta2_deg", "L"),
        # the paper's h: counted from N (H/d of Table 2), so the headline sets it beside that
        headline_condition=(("height", "N"),)),
    Law("eq1_censored", "Eq. 1", "Eq. 1 flow rule (censored)",
        "Eq. 1 per (Gamma, lambda/d) with the h_stop bounds as censored points",
        ("theta1_deg", "theta2_deg", "L"),
        "h_stop cases of kind 'value' (Gaussian, sigma = bracket half width) and "
        "'upper_bound' / 'lower_bound' (censored) per (Gamma, lambda/d)", "fig03",
        model=flow_rule_hstop),
    Law("eq2", "Eq. 2", "Eq. 2 packing fraction",
        "Eq. 2 packing fraction against theta (gravity scenes)", ("c3D",),
        "steady gravity scenes at the lambda/d of the theta_c fit; phi_max imposed", "fig04",
        headline=("c3D",)),
    Law("phi_bulk", "Fig. 8d", "Fig. 8d bulk packing fraction",
        "mean bulk phi of the vibration-driven scenes (Fig. 8d)", ("phi_bulk",),
        "steady vibrated scenes per theta", "fig08"),
    Law("eq4_bagnold", "Eq. 4", "Eq. 4 Bagnold profile", "Eq. 4 Bagnold profile per gravity scene",
        ("a_bagnold",), _PROFILE, "fig05"),
    Law("eq4_linear", "Eq. 4 (linear)", "Eq. 4 alternative: linear profile",
        "linear profile per gravity scene (thin-pile alternative to Eq. 4)",
        ("b_linear", "v0_linear"), _PROFILE, "fig05"),
    Law("eq4_r2", "Eq. 4", "Eq. 4 Bagnold vs linear (R^2)",
        "R^2 of the Bagnold and the linear fit per gravity scene", ("r2_bagnold", "r2_linear"),
        _PROFILE),
    Law("eq5", "Eq. 5", "Eq. 5 Pouliquen scaling", "Eq. 5 Pouliquen scaling",
        ("beta_pouliquen",), _FROUDE),
    Law("eq6_surface", "Eq. 6", "Eq. 6 surface Froude",
        "Eq. 6 surface Froude number v_s/sqrt(gh) (Fig. 7; extra hstop_eff: "
        "nv_x_d_over_lambda or nv)", ("c_surface",), _FROUDE, "fig07",
        formula="Eq. 6: {c_surface:.3f} (h/h_stop_NV − 1)"),
    Law("eq6_ratio", "Eq. 6", "Eq. 6 velocity ratio <v/v_s>", "<v/v_s> (Fig. 7 inset)",
        ("v_over_vs",), _FROUDE, "fig07"),
    Law("eq6_beta", "Eq. 6", "Eq. 6 Froude (c x <v/v_s>)", "beta_tilde = c_surface x <v/v_s>",
        ("beta_tilde",), _FROUDE, "fig07", headline=("beta_tilde",)),
    Law("eq6_direct", "Eq. 6", "Eq. 6 Froude (direct)", "Eq. 6 fitted directly on v/sqrt(gh)",
        ("beta_tilde_direct",), _FROUDE),
    Law("gamma_c", "Fig. 6", "Fig. 6 critical relative acceleration",
        f"Gamma_c at theta/theta_c = {paper.THETA_C_RATIO:g} (Fig. 6)", ("h0_over_d", "Gamma_c"),
        "h_stop cases (kind 'value', lambda/d of the theta_c fit) at the tested angle "
        f"nearest theta/theta_c = {paper.THETA_C_RATIO:g}, within {THETA_C_RATIO_TOL:g}",
        "fig06", headline=("Gamma_c",)),
    Law("eq7", "Eq. 7", "Eq. 7 exponential profile", "Eq. 7 exponential profile per vibrated scene",
        ("vs_over_sqrt_gd", "xi_over_d"), _PROFILE, "fig09"),
    Law("eq7_slip", "Eq. 7 (slip)", "Eq. 7 exponential profile with slip",
        "Eq. 7 with a slip velocity at the bed per vibrated scene",
        ("v0_slip_over_sqrt_gd", "vs_slip_over_sqrt_gd", "xi_slip_over_d"), _PROFILE),
    Law("xi_power", "Fig. 10", "Fig. 10 xi/d power law in Gamma",
        "xi/d power law in Gamma (Fig. 10)", ("xi_prefactor", "xi_exponent"),
        "converged Eq. 7 fits of the steady vibrated scenes (N = "
        f"{', '.join(str(n) for n in paper.XI_EXCLUDED_N)} left out when other N exist)",
        "fig10",
        formula="fit: exponent {xi_exponent:.2f} ± {xi_exponent_std:.2f}",
        headline=("xi_exponent",)),
    Law("xi_power_slip", "Fig. 10", "Fig. 10 xi/d (Eq. 7 with slip) power law in Gamma",
        "xi/d (Eq. 7 with slip) power law in Gamma", ("xi_prefactor", "xi_exponent"),
        "converged Eq. 7 (slip) fits, as xi_power"),
    Law("delta_power", "Fig. 10", "Fig. 10 delta/(beta d) power law in Gamma",
        "delta/(beta d) power law in Gamma (Fig. 10)", ("xi_prefactor", "xi_exponent"),
        "converged Eq. 12 fits with beta of Eq. 9, as xi_power", "fig10",
        formula="fit: exponent {xi_exponent:.2f} ± {xi_exponent_std:.2f}",
        headline=("xi_exponent",), headline_condition=(("T", "total"),)),
    Law("eq9", "Eq. 9", "Eq. 9 shear rate vs temperature (loglog)",
        "Eq. 9 shear rate against temperature over the vibrated scenes (extra "
        "temperature: total or incoherent)", ("alpha", "beta"),
        _BULK + ", T > 0 and shear rate > 0, T and shear rate joined by z", "fig11",
        z_margins_d=BULK_FIT_MARGINS_D, headline=("alpha", "beta")),
    Law("eq10", "Eq. 10", "Eq. 10 temperature decay",
        "Eq. 10 temperature decay per vibrated scene (total and incoherent T)",
        ("T0_over_Tmax", "ell_over_d"), _BULK + ", T > 0", "fig12",
        z_margins_d=BULK_FIT_MARGINS_D),
    Law("eq12", "Eq. 12", "Eq. 12 v_y envelope (rms)", "Eq. 12 v_y envelope per vibrated scene",
        ("gamma_vy", "kappa", "delta_over_d"),
        _PROFILE + f" where the envelope stands clear of {VY_CLEAR_FACTOR:g} x its noise floor",
        "fig13",
        formula="±{gamma_vy:.3f} exp(−{kappa:.3f} z/d)", headline=("kappa",)),
):
    register(_law)
del _law


def paper_law_keys() -> tuple[str, ...]:
    """The keys of the laws fitted by :mod:`granflow.analysis.sweep_fits`'s own rules."""
    return _PAPER_KEYS


_PAPER_KEYS = tuple(LAWS)


def extra_laws() -> list[Law]:
    """Registered laws with their own ``analyse`` rule (not among the paper's)."""
    return [lw for k, lw in LAWS.items() if k not in _PAPER_KEYS and lw.analyse is not None]


#: the start of the message of a fit the study's grid cannot make (no chain, no scene of the
#: regime, fewer tested points than the law has parameters + 1), whatever the data: not a
#: failure (granflow.analysis.applicable)
GRID_LIMITED = "not applicable to this grid: "


def headline_parameters() -> tuple[str, ...]:
    """The parameters of the README's headline table, in the registry's order."""
    out: list[str] = []
    for lw in LAWS.values():
        out += [p for p in lw.headline if p not in out]
    return tuple(out)
