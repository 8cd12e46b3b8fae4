"""The vibration regime under both readings of the base, from stored data.

The paper vibrates "the xy-plane" (Sec. 2.1) and builds the rough bed "by fixing a thin
layer of particles" (Sec. 2.2). ``vibration.floor`` reads that either way: ``moving`` (the
flat floor under the bed spheres moves with them) or ``still`` (only the bed spheres
vibrate). This module works on two small stored files (``reference/vibration/``):

* the per-seed fits of both readings (:func:`per_seed_records` of each study's ``fits.nc``):
  :func:`law_summaries` gives every law's mean ± standard error over beds, its verdict
  against the paper's band, and the difference between the readings with its error;
* the vibrated scenes' depth profiles, scaled (:func:`reduce_sweep`): the fit-choice table
  of ξ and Eq. 9 (:func:`fit_choice_rows`) and the candidates for Eq. 12's γ
  normalisation (:func:`gamma_candidates`) are computed from them.

Units in the reduced profiles: z/d above the bed top, v/√(gd), T/(gd), γ̇ √(d/g).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import xarray as xr

from granflow.analysis import fits, laws
from granflow.analysis import vy_envelope as envelope
from granflow.analysis.fitting import FitFailure
from granflow.core.paper_values import lookup
from granflow.model.scene import Vibration
from granflow.reduce.scaling import shear_rate_scale, temperature_scale, velocity_scale

__all__ = ["READINGS", "LawSpec", "LAW_SPECS", "LawSummary", "per_seed_records",
           "law_summaries", "reduce_sweep", "Choice", "XI_CHOICES", "EQ9_CHOICES",
           "xi_exponent_per_seed", "eq9_per_seed", "fit_choice_rows", "peak_velocity",
           "wave_amplitude", "gamma_candidates", "mean_se"]

#: the two readings of the paper's vibrated base (config key ``vibration.floor``)
READINGS = ("moving", "still")
#: the reduced profile variables (sweep variable, scale kind)
_PROFILE_VARS = (("vx", "v"), ("T", "T"), ("T_incoherent", "T"), ("shear_rate", "s"))


@dataclass(frozen=True)
class LawSpec:
    """One law of the readings' table: its label, fits.csv parameter and condition pattern."""

    label: str
    parameter: str
    condition: str  # a regular expression the whole fits.csv condition matches


#: δ/(βd)'s exponent is the same with either T (β only scales δ/(βd)): the total T's row
LAW_SPECS: tuple[LawSpec, ...] = (
    LawSpec("ξ exponent (Fig. 10)", "xi_exponent", r"theta=20"),
    LawSpec("δ/(βd) exponent, total T", "xi_exponent",
            r"theta=20, quantity=delta_over_beta_d, T=total"),
    LawSpec("Eq. 9 α, total T", "alpha", r"theta=20, T=total"),
    LawSpec("Eq. 9 β, total T", "beta", r"theta=20, T=total"),
    LawSpec("Eq. 9 α, incoherent T", "alpha", r"theta=20, T=incoherent"),
    LawSpec("Eq. 9 β, incoherent T", "beta", r"theta=20, T=incoherent"),
    LawSpec("κ (Eq. 12, Γ = 2.13)", "kappa", r"theta=20, N=\d+, gamma=2\.13, .*"),
    LawSpec("γ (Eq. 12, Γ = 2.13)", "gamma_vy", r"theta=20, N=\d+, gamma=2\.13, .*"),
)


def mean_se(values: Iterable[float]) -> tuple[float, float, int]:
    """(mean, standard error std(ddof=1)/√n, n) of the finite values (NaN s.e. for n < 2)."""
    v = np.asarray([x for x in values if math.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan, math.nan, 0
    se = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan
    return float(v.mean()), se, int(v.size)


def per_seed_records(fits_ds: xr.Dataset, reading: str) -> list[dict[str, Any]]:
    """One record per seed of every fit of :data:`LAW_SPECS` in a study's ``fits.nc``.

    Parameters
    ----------
    fits_ds : xarray.Dataset
        The fits Dataset (:mod:`granflow.analysis.fit_store`) with ``value_per_seed``.
    reading : str
        ``moving`` or ``still``: the study's ``vibration.floor``.

    Returns
    -------
    list of dict
        ``reading, seed, label, parameter, condition, value`` (NaN where that seed's fit
        failed), ``converged`` (0/1) and ``message``.
    """
    if reading not in READINGS:
        raise ValueError(f"reading = {reading!r}: one of {READINGS}")
    params = [str(p) for p in fits_ds["parameter"].values]
    conds = [str(c) for c in fits_ds["condition"].values]
    seeds = [int(s) for s in fits_ds["seed"].values]
    out: list[dict[str, Any]] = []
    for spec in LAW_SPECS:
        j = params.index(spec.parameter) if spec.parameter in params else -1
        for k, cond in enumerate(conds):
            if j < 0 or not re.fullmatch(spec.condition, cond):
                continue
            if not math.isfinite(float(fits_ds["order"].isel(fit=k, parameter=j).item())) or \
                    float(fits_ds["order"].isel(fit=k, parameter=j).item()) < 0:
                continue  # the parameter is not one of this fit's
            for s, seed in enumerate(seeds):
                conv = int(fits_ds["converged_per_seed"].isel(fit=k, seed=s).item())
                value = float(fits_ds["value_per_seed"].isel(fit=k, parameter=j, seed=s).item())
                out.append({"reading": reading, "seed": seed, "label": spec.label,
                            "parameter": spec.parameter, "condition": cond,
                            "value": value if conv else math.nan, "converged": conv,
                            "message": "" if conv else str(fits_ds["message"].isel(fit=k).item())})
    return out


@dataclass(frozen=True)
class LawSummary:
    """One law over beds under both readings, and their difference (still − moving)."""

    label: str
    parameter: str
    condition: str
    paper: float
    stats: Mapping[str, tuple[float, float, int]]  # reading -> (mean, s.e., n)
    verdicts: Mapping[str, str]
    failures: Mapping[str, str]  # reading -> why some seeds failed ("" when none did)

    @property
    def difference(self) -> tuple[float, float]:
        """(still − moving, its error: the two standard errors in quadrature)."""
        (m1, e1, _), (m2, e2, _) = self.stats["moving"], self.stats["still"]
        return m2 - m1, math.hypot(e1, e2)


def _verdict(parameter: str, mean: float, paper: float, n: int) -> str:
    if n == 0:
        return "fit failed"
    return laws.verdict(parameter, mean, paper) or "no paper value"


def law_summaries(records: Sequence[Mapping[str, Any]]) -> list[LawSummary]:
    """Every law of :data:`LAW_SPECS` present in ``records`` (both readings), summarised.

    The verdict is the registry's band (:func:`granflow.analysis.laws.verdict`) applied to
    the mean over beds; a reading whose every seed failed is "fit failed" and shows no
    value.
    """
    out = []
    keys = []
    for r in records:
        key = (r["label"], r["parameter"], r["condition"])
        if key not in keys:
            keys.append(key)
    for label, parameter, condition in keys:
        stats, verdicts, failures = {}, {}, {}
        pv = lookup(parameter, condition)
        paper = pv.value if pv is not None else math.nan
        for reading in READINGS:
            rows = [r for r in records if (r["label"], r["condition"], r["reading"]) ==
                    (label, condition, reading)]
            stats[reading] = mean_se(float(r["value"]) for r in rows if int(r["converged"]))
            verdicts[reading] = _verdict(parameter, stats[reading][0], paper,
                                         stats[reading][2])
            failures[reading] = "; ".join(f"seed {r['seed']}: {r['message']}" for r in rows
                                          if not int(r["converged"]))
        out.append(LawSummary(label, parameter, condition, paper, stats, verdicts, failures))
    return out


# ----------------------------------------------------------------------- reduced profiles
def reduce_sweep(sweep: xr.Dataset, reading: str, frequency: float) -> xr.Dataset:
    """The vibrated scenes (Γ > 0) of a study's ``sweep.nc``, scaled, with a reading coord.

    Keeps ``vx`` (v/√(gd)), ``T`` and ``T_incoherent`` (T/(gd)), ``shear_rate``
    (γ̇ √(d/g)) on (scene, z) and ``vy_phase`` (v_y/√(gd)) on (scene, phase, z), with the
    scalars ``h_over_d`` and ``steady`` and the coordinates ``gamma``, ``seed``,
    ``n_paper`` and ``reading``; attributes ``d``, ``lambda_over_d`` (the scenes' one value)
    and ``frequency`` (Hz, the study's ``vibration.frequency``).
    """
    if reading not in READINGS:
        raise ValueError(f"reading = {reading!r}: one of {READINGS}")
    d = float(sweep.attrs["d"])
    scale = {"v": velocity_scale(d), "T": temperature_scale(d), "s": shear_rate_scale(d)}
    vib = np.flatnonzero(sweep["gamma"].values.astype(float) > 0)
    sw = sweep.isel(scene=vib)
    data = {name: (("scene", "z"), sw[name].values.astype(np.float32) / scale[kind])
            for name, kind in _PROFILE_VARS}
    data["vy_phase"] = (("scene", "phase", "z"),
                        sw["vy_phase"].transpose("scene", "phase", "z").values.astype(
                            np.float32) / scale["v"])
    data["h_over_d"] = ("scene", sw["h_over_d"].values.astype(float))
    data["steady"] = ("scene", sw["steady"].values.astype(np.int8))
    coords = {"z_over_d": ("z", sw["z_over_d"].values.astype(float)),
              "scene_name": ("scene", [str(s) for s in sw["scene"].values]),
              "gamma": ("scene", sw["gamma"].values.astype(float)),
              "seed": ("scene", sw["seed"].values.astype(np.int64)),
              "n_paper": ("scene", sw["n_paper"].values.astype(np.int64)),
              "reading": ("scene", np.array([reading] * vib.size))}
    lam = sorted({float(x) for x in sw["lambda_over_d"].values}) if "lambda_over_d" in sw \
        else []
    if len(lam) > 1:
        raise ValueError(f"the vibrated scenes have several lambda/d {lam}: reduce one bed")
    attrs = {"d": d, "reading": reading, "frequency": float(frequency),
             "units": "z/d above the bed top; v/sqrt(gd); T/(gd); shear rate sqrt(d/g)"}
    if lam:
        attrs["lambda_over_d"] = lam[0]
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _scenes(profiles: xr.Dataset, reading: str, seed: int) -> list[int]:
    """Indices of the steady vibrated scenes of one reading and seed, by Γ."""
    idx = [k for k in range(profiles.sizes["scene"])
           if str(profiles["reading"].isel(scene=k).values) == reading
           and int(profiles["seed"].isel(scene=k).values) == seed and int(profiles["steady"].isel(scene=k).values)]
    return sorted(idx, key=lambda k: float(profiles["gamma"].isel(scene=k).values))


def _seeds(profiles: xr.Dataset, reading: str) -> list[int]:
    mask = profiles["reading"].values.astype(str) == reading
    return sorted({int(s) for s in profiles["seed"].isel(scene=np.flatnonzero(mask)).values})


# ----------------------------------------------------------------------- fit choices
@dataclass(frozen=True)
class Choice:
    """One option of one fit choice: the keyword arguments it sets, whether the paper's
    text gives it (``paper``: the words, empty when the text does not choose) and whether
    it enters the systematic error of :func:`choice_error`."""

    knob: str
    option: str
    kwargs: Mapping[str, Any]
    paper: str = ""
    baseline: bool = False
    #: False: shown, but left out of the systematic error (the option does not fit the law)
    systematic: bool = True


#: ξ (Eq. 7, Fig. 10): the window in z, the velocity fitted, where the bed's top is taken.
#: A window is (z/d ≥ lo, z/d ≤ hi_frac h/d − hi_off); z > 0 when lo is 0.
XI_CHOICES: tuple[Choice, ...] = (
    Choice("window", "0 < z ≤ h", {"window": (0.0, 1.0, 0.0)}, baseline=True),
    Choice("window", "0 < z ≤ h/2", {"window": (0.0, 0.5, 0.0)}),
    Choice("window", "1d ≤ z ≤ h", {"window": (1.0, 1.0, 0.0)}),
    Choice("window", "0 < z ≤ h − 2d", {"window": (0.0, 1.0, 2.0)}),
    Choice("velocity", "v_x, v(0) = 0", {"slip": False},
           paper="Eq. 7 as written: v(0) = 0", baseline=True),
    Choice("velocity", "v_x − v_slip (v0 fitted)", {"slip": True}),
    Choice("bed top", "bed-sphere tops", {"origin_shift": 0.0}, baseline=True),
    Choice("bed top", "bed-sphere centres (λ/2 lower)", {"origin_shift": 0.5}),
    Choice("bed top", "the floor (λ lower)", {"origin_shift": 1.0}),
)

#: Eq. 9: which T, which depths, the layers within 2d of the bed. A band is
#: (z/d ≥ lo, z/d ≤ hi_frac h/d − hi_off).
EQ9_CHOICES: tuple[Choice, ...] = (
    Choice("T", "total", {"temperature": "T"},
           paper="Eq. 8 on period-averaged data (Sec. 2.1): about the period mean",
           baseline=True),
    Choice("T", "incoherent", {"temperature": "T_incoherent"}),
    Choice("depths", "1d ≤ z ≤ h − 2d (bulk)", {"band": (1.0, 1.0, 2.0)}, baseline=True),
    Choice("depths", "0 < z ≤ h (all)", {"band": (0.0, 1.0, 0.0)}),
    Choice("depths", "1d ≤ z ≤ h/2 (lower half)", {"band": (1.0, 0.5, 0.0)}),
    Choice("depths", "h/2 ≤ z ≤ h − 2d (upper half)", {"band": (-0.5, 1.0, 2.0)},
           systematic=False),  # the plateau: γ̇ within its noise, T over a factor ~3 only
    Choice("near bed", "from 1d", {"band": (1.0, 1.0, 2.0)}, baseline=True),
    Choice("near bed", "from 2d (layers within 2d out)", {"band": (2.0, 1.0, 2.0)}),
    Choice("near bed", "from z > 0 (layers within 2d in)", {"band": (0.0, 1.0, 2.0)}),
)


def _in_band(z: np.ndarray, h: float, band: tuple[float, float, float]) -> np.ndarray:
    """z/d inside (lo, hi_frac h − hi_off); lo = 0 is z > 0, a negative lo is −lo × h."""
    lo, frac, off = band
    low = (z > 0) if lo == 0 else (z >= (-lo * h if lo < 0 else lo))
    return low & (z <= frac * h - off)


def _xi_of_scene(profiles: xr.Dataset, k: int, window: tuple[float, float, float],
                 slip: bool, origin_shift: float) -> tuple[float, float]:
    """(ξ/d, its error) of Eq. 7 on scene k; NaN where the fit fails."""
    z = profiles["z_over_d"].values
    v = profiles["vx"].isel(scene=k).values.astype(float)
    h = float(profiles["h_over_d"].isel(scene=k).values)
    s = origin_shift * float(profiles.attrs.get("lambda_over_d", 3.0))
    lo, frac, off = window
    keep = ((z + s > 0) if lo == 0 else (z >= lo)) & (z <= frac * h - off) & np.isfinite(v)
    if slip:
        f = fits.fit_exponential_profile_slip(z[keep] + s, v[keep], h + s)
        name = "xi_slip_over_d"
    else:
        f = fits.fit_exponential_profile(z[keep] + s, v[keep], h + s)
        name = "xi_over_d"
    return (f.value(name), f.std(name)) if f.converged else (math.nan, math.nan)


def xi_exponent_per_seed(profiles: xr.Dataset, reading: str, *,
                         window: tuple[float, float, float] = (0.0, 1.0, 0.0),
                         slip: bool = False, origin_shift: float = 0.0) -> dict[int, float]:
    """The ξ exponent p of ξ/d ∝ Γ^p for every seed of one reading, under one fit choice.

    Parameters
    ----------
    profiles : xarray.Dataset
        Reduced profiles (:func:`reduce_sweep`, both readings concatenated on ``scene``).
    reading : str
        ``moving`` or ``still``.
    window : (float, float, float)
        z/d ≥ lo (z > 0 for lo = 0) and z/d ≤ hi_frac h/d − hi_off, on the bed-top scale.
    slip : bool
        Fit Eq. 7 with a slip velocity v0 at the bed (v_x − v_slip) instead of v(0) = 0.
    origin_shift : float
        Take z = 0 this many λ below the bed-sphere tops (H grows by as much).

    Returns
    -------
    dict
        seed -> p (NaN where fewer than two Γ give a ξ).
    """
    out = {}
    for seed in _seeds(profiles, reading):
        idx = _scenes(profiles, reading, seed)
        pts = [(float(profiles["gamma"].isel(scene=k).values), *_xi_of_scene(profiles, k, window, slip,
                                                                   origin_shift)) for k in idx]
        g, xi, err = (np.array(c, dtype=float) for c in zip(*pts)) if pts else ([], [], [])
        f = fits.fit_xi_power_law(g, xi, err)
        out[seed] = f.value("xi_exponent") if f.converged else math.nan
    return out


def eq9_per_seed(profiles: xr.Dataset, reading: str, *, temperature: str = "T",
                 band: tuple[float, float, float] = (1.0, 1.0, 2.0)
                 ) -> dict[int, tuple[float, float]]:
    """Eq. 9's (α, β) for every seed of one reading: the seed's steady vibrated scenes
    pooled, the bins in ``band`` (see :data:`EQ9_CHOICES`) with T and γ̇ both > 0."""
    z = profiles["z_over_d"].values
    out = {}
    for seed in _seeds(profiles, reading):
        ts, ss = [], []
        for k in _scenes(profiles, reading, seed):
            h = float(profiles["h_over_d"].isel(scene=k).values)
            t = profiles[temperature].isel(scene=k).values.astype(float)
            s = profiles["shear_rate"].isel(scene=k).values.astype(float)
            keep = _in_band(z, h, band) & np.isfinite(t) & np.isfinite(s)
            ts.append(t[keep])
            ss.append(s[keep])
        try:
            f = fits.fit_shear_rate_temperature(np.concatenate(ts) if ts else [],
                                                np.concatenate(ss) if ss else [])
        except FitFailure:
            f = None
        out[seed] = (f.value("alpha"), f.value("beta")) if f is not None and f.converged \
            else (math.nan, math.nan)
    return out


#: the laws of the fit-choice table: (label, parameter, choices, value of a choice per seed)
def _choice_values(profiles: xr.Dataset, reading: str, law: str,
                   choice: Choice) -> dict[int, float]:
    if law == "xi_exponent":
        kw = {"window": (0.0, 1.0, 0.0), "slip": False, "origin_shift": 0.0, **choice.kwargs}
        return xi_exponent_per_seed(profiles, reading, **kw)
    kw = {"temperature": "T", "band": (1.0, 1.0, 2.0), **choice.kwargs}
    ab = eq9_per_seed(profiles, reading, **kw)
    j = 0 if law == "alpha" else 1
    return {seed: v[j] for seed, v in ab.items()}


FIT_CHOICE_LAWS: tuple[tuple[str, str, tuple[Choice, ...]], ...] = (
    ("ξ exponent", "xi_exponent", XI_CHOICES),
    ("Eq. 9 α", "alpha", EQ9_CHOICES),
    ("Eq. 9 β", "beta", EQ9_CHOICES),
)


def fit_choice_rows(profiles: xr.Dataset) -> list[dict[str, Any]]:
    """The fit-choice table: every option of every choice (the others at their baseline),
    per reading the mean ± s.e. over beds.

    Returns
    -------
    list of dict
        ``law, parameter, knob, option, paper`` (the paper's words where its text makes
        the choice), ``baseline`` and, per reading, ``<reading>`` = (mean, s.e., n).
    """
    rows = []
    for label, parameter, choices in FIT_CHOICE_LAWS:
        for ch in choices:
            row: dict[str, Any] = {"law": label, "parameter": parameter, "knob": ch.knob,
                                   "option": ch.option, "paper": ch.paper,
                                   "baseline": ch.baseline, "systematic": ch.systematic}
            for reading in READINGS:
                vals = _choice_values(profiles, reading, parameter, ch)
                row[reading] = mean_se(vals.values())
            rows.append(row)
    return rows


def choice_error(rows: Sequence[Mapping[str, Any]], parameter: str, reading: str,
                 fixed_knobs: Sequence[str] = ("velocity", "T")) -> dict[str, Any]:
    """The baseline value of one law with the error its verdict uses.

    The systematic part is, for every knob the paper's text does not choose (no option
    with ``paper`` words, and not in ``fixed_knobs``: knobs reported as separate laws),
    half the range of its options' means (those with ``systematic``); these add in
    quadrature with the baseline's standard error over beds.

    Returns
    -------
    dict
        ``mean, se, systematic, error, paper, verdict`` and ``sigma_out`` (distance from the
        band's nearest edge in units of ``error``, 0 inside the band).
    """
    mine = [r for r in rows if r["parameter"] == parameter]
    base = next(r for r in mine if r["baseline"])
    mean, se, _ = base[reading]
    knobs = []
    for r in mine:
        if r["knob"] not in knobs:
            knobs.append(r["knob"])
    sys2 = 0.0
    for knob in knobs:
        opts = [r for r in mine if r["knob"] == knob]
        if knob in fixed_knobs or any(r["paper"] for r in opts):
            continue
        means = [r[reading][0] for r in opts
                 if r.get("systematic", True) and math.isfinite(r[reading][0])]
        if len(means) > 1:
            sys2 += (0.5 * (max(means) - min(means))) ** 2
    sysv = math.sqrt(sys2)
    err = math.hypot(se, sysv) if math.isfinite(se) else sysv
    pv = lookup(parameter, "theta=20")
    paper = pv.value if pv is not None else math.nan
    band = laws.band_of(parameter)
    out = {"mean": mean, "se": se, "systematic": sysv, "error": err, "paper": paper,
           "verdict": _verdict(parameter, mean, paper, 1 if math.isfinite(mean) else 0),
           "sigma_out": math.nan}
    if band is not None and math.isfinite(paper) and math.isfinite(mean):
        lo, hi = band.limits(paper)
        dist = max(lo - mean, mean - hi, 0.0)
        out["sigma_out"] = dist / err if err > 0 else (0.0 if dist == 0 else math.inf)
    return out


# ----------------------------------------------------------------------- Eq. 12's γ
def peak_velocity(gamma: float, frequency: float, d: float) -> float:
    """The bed's peak velocity A ω/√(gd) for Γ = A ω²/g at ``frequency`` (Hz)."""
    vib = Vibration(gamma=gamma, frequency=frequency)
    return vib.amplitude * vib.omega / velocity_scale(d)


def wave_amplitude(vy: np.ndarray, z_over_d: np.ndarray, z_at: float) -> float:
    """The amplitude f(z_at) of a phase-resolved wave v_y(phase, z) = f(z) cos(ωt + φ).

    sqrt(2 ⟨v_y²⟩) over equally spaced phases (:func:`granflow.analysis.vy_envelope.vy_envelope`,
    exact for a sinusoid sampled at ≥ 3 phases), linearly interpolated in z; NaN outside
    the finite bins.
    """
    env = np.asarray(envelope.vy_envelope(np.asarray(vy, dtype=float)), dtype=float)
    z = np.asarray(z_over_d, dtype=float)
    ok = np.isfinite(env) & np.isfinite(z)
    if ok.sum() < 2 or not (z[ok].min() <= z_at <= z[ok].max()):
        return math.nan
    return float(np.interp(z_at, z[ok], env[ok]))


#: the first bead layer's centre above the bed top (z/d)
FIRST_LAYER_Z = 0.5


def gamma_candidates(profiles: xr.Dataset, reading: str, gamma: float = 2.13,
                     frequency: float | None = None) -> list[dict[str, Any]]:
    """The candidates for Eq. 12's γ at ``gamma`` under one reading, none fitted to the
    paper's number: the bed's peak velocity A ω/√(gd), its rms (÷√2), its per-period mean
    |v_y| (÷π/2), the measured amplitude at the first bead layer (z = d/2) and the
    measured γ of Eq. 12 (its fit extrapolated to z = 0).

    Returns
    -------
    list of dict
        ``candidate``, ``value`` = (mean, s.e., n) over beds, ``paper``, ``verdict`` and
        ``computed`` (True for the three computed from Γ and f, not measured).
    """
    freq = float(frequency if frequency is not None else profiles.attrs["frequency"])
    peak = peak_velocity(gamma, freq, float(profiles.attrs["d"]))
    z = profiles["z_over_d"].values
    first, fitted = [], []
    for seed in _seeds(profiles, reading):
        idx = [k for k in _scenes(profiles, reading, seed)
               if math.isclose(float(profiles["gamma"].isel(scene=k).values), gamma, rel_tol=1e-6)]
        for k in idx:
            vy = profiles["vy_phase"].isel(scene=k).values.astype(float)
            vy = vy[np.isfinite(vy).any(axis=1)]
            first.append(wave_amplitude(vy, z, FIRST_LAYER_Z))
            keep = (z > 0) & (z <= float(profiles["h_over_d"].isel(scene=k).values))
            f = envelope.fit_vy_envelope_clear(vy[:, keep], z[keep])
            fitted.append(f.value("gamma_vy") if f.converged else math.nan)
    pv = lookup("gamma_vy", f"theta=20, N=62500, gamma={gamma:g}")
    paper = pv.value if pv is not None else math.nan
    rows = [("peak A ω/√(gd)", (peak, math.nan, 1)),
            ("rms, peak ÷ √2", (peak / math.sqrt(2.0), math.nan, 1)),
            ("per-period mean of the magnitude of v_y, peak ÷ (π/2)",
             (peak * 2.0 / math.pi, math.nan, 1)),
            (f"measured amplitude at the first bead layer (z = {FIRST_LAYER_Z:g}d)",
             mean_se(first)),
            ("measured γ of Eq. 12 (fit at z = 0)", mean_se(fitted))]
    return [{"candidate": name, "value": value, "paper": paper, "computed": k < 3,
             "verdict": _verdict("gamma_vy", value[0], paper, value[2])}
            for k, (name, value) in enumerate(rows)]
