"""The paper's fits on the sweep and h_stop datasets (Sections 3.1-3.3).

:func:`analyse` returns ``(Condition, FitResult)`` pairs of one realization in the paper's
order (Eqs. 1, 2, 4, 5-6, Fig. 6, Fig. 8d, Eqs. 7, 10, 12, 9, Fig. 10), then the laws
registered with their own rule (:mod:`granflow.analysis.laws`); every FitResult carries
``extra["key"]`` (its law) and, per scene, ``extra["scene"]``. :func:`analysis_dataset`
fits every realization (the ``seed`` coordinate of the sweep's ``scene`` and the h_stop
``case`` dimension) and combines them into the fits Dataset of
:mod:`granflow.analysis.fit_store` (written as ``fits.nc`` / ``fits.csv`` by
:func:`granflow.analysis.fit_store.write_fits`).

Inputs: the sweep dataset of :mod:`granflow.reduce.collect`; the h_stop dataset
(``RESULTS/hstop/hstop.nc`` of the study: dim ``case``, coords ``theta`` (degree), ``gamma``,
``lambda_over_d``, ``seed``; ``h_stop_over_d``, ``half_width_over_d``, ``kind``).

Rules (the fit ranges are the registry's):

* unsteady scenes never enter a fit unless ``include_unsteady`` (then flagged);
* θc is θ1 of the Γ = 0 Eq. 1 fit at d/λ = 1/3; the fits that need it fail without it;
* Eq. 1 uses kind "value" only; ``eq1_censored`` adds the bounds as censored points;
* Eqs. 5-6: h_stop_NV(θ) from that fit, h_stop^eff = h_stop_NV × d/λ (``hstop_eff=
  nv_x_d_over_lambda``) and = h_stop_NV (``hstop_eff=nv``, beside the paper's 0.108);
* Γc at the tested angle nearest θ/θc = 1.05, within ±0.025;
* Eqs. 9, 10: bulk bins, both temperatures (``T=total`` and ``T=incoherent``);
* Fig. 10 leaves out the paper's N = 37500 when other N exist; δ/(βd) uses β of Eq. 9;
* a law whose inputs the grid cannot make (no chain, no vibrated scene, fewer grid points
  than its parameters + 1) is not applicable to this grid
  (:mod:`granflow.analysis.applicable`), and so is every law that needs its result.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any, Iterable, Sequence

import numpy as np
import xarray as xr

from granflow.analysis import applicable, fits, laws
from granflow.analysis.applicable import PREFIX as NA
from granflow.analysis.fit_store import (
    SEED_UNKNOWN,
    combine_realizations,
    fits_dataset,
    same,
    xi_points_of,
)
from granflow.analysis.fits import FitResult, failed
from granflow.analysis.laws import FLOWING_V_OVER_SQRT_GD
from granflow.core import paper_values as paper
from granflow.core.paper_values import Condition
from granflow.model.scene import G
from granflow.reduce.scaling import shear_rate_scale, temperature_scale, velocity_scale

__all__ = ["analyse", "analysis_dataset", "realizations", "bulk_pairs", "BinMismatchError",
           "TEMPERATURES", "HSTOP_EFF", "flow_rule_fits", "theta_c_fit", "froude_table",
           "gravity_fits", "vibration_fits", "scene_condition", "select", "open_hstop"]

#: the two h_stop^eff of Eq. 6: (condition token, factor applied to h_stop_NV)
HSTOP_EFF = (("nv_x_d_over_lambda", "d/lambda"), ("nv", "1"))
#: the two granular temperatures: (condition token, sweep variable)
TEMPERATURES = (("total", "T"), ("incoherent", "T_incoherent"))
#: the bulk bins of Eqs. 9 and 10 (the registry's margins from the bed and the free surface)
EQ10_BED_MARGIN_D, EQ10_SURFACE_MARGIN_D = laws.law("eq10").z_margins_d

Pair = tuple[str, FitResult]


# -------------------------------------------------------------------------------- helpers
def _tag(fit: FitResult, key: str, **extra: Any) -> FitResult:
    """Copy of ``fit`` with ``extra["key"]`` and more extras set."""
    return dataclasses.replace(fit, extra={**fit.extra, "key": key, **extra})


def _fail(key: str, message: str, n_points: int = 0, **extra: Any) -> FitResult:
    """A fit of law ``key`` that was not made: a failure, or, when ``message`` starts with
    :data:`granflow.analysis.applicable.PREFIX`, a law the grid cannot feed."""
    lw = laws.law(key)
    return failed(lw.name, lw.params, message, n_points, key=key, **extra)


def _short(key: str, have: int, what: str) -> str:
    """The not-applicable message of law ``key`` when the grid has fewer ``what`` (``have``)
    than it needs (:func:`granflow.analysis.applicable.need`), else ""."""
    n = applicable.need(key)
    if have >= n:
        return ""
    return f"{NA}{have} {what} in the grid; {laws.law(key).equation} needs at least {n}"


def _renamed(fit: FitResult, key: str) -> FitResult:
    """``fit`` under the name of the registered law ``key`` (a fit function shared by laws)."""
    return dataclasses.replace(fit, name=laws.law(key).name)


def scene_condition(theta: float, n_paper: int | None = None, gamma: float | None = None,
                    lambda_over_d: float | None = None, unsteady: bool = False) -> Condition:
    """``"theta=20, N=62500, gamma=2.13, lambda_over_d=3"`` (N is Table 2's N), carrying the
    numbers."""
    return Condition(theta=float(theta), N=None if n_paper is None else int(n_paper),
                     gamma=None if gamma is None else float(gamma),
                     lambda_over_d=None if lambda_over_d is None else float(lambda_over_d),
                     unsteady=bool(unsteady))


def select(pairs: Iterable[Pair], key: str, **match: Any) -> list[Pair]:
    """The pairs whose ``extra["key"]`` is ``key`` and whose extras equal ``match``."""
    out = []
    for cond, fit in pairs:
        if fit.extra.get("key") != key:
            continue
        if all(same(fit.extra.get(k), v) for k, v in match.items()):
            out.append((cond, fit))
    return out


def _scenes(sweep: xr.Dataset, regime: str | None = None, vibrated: bool | None = None,
            lambda_over_d: float | None = None) -> list[str]:
    """The names of the scenes of a regime (vibrated or not, at a λ/d), in the sweep's
    order; every scene is then selected by its name (``sel(scene=name)``)."""
    idx = []
    for name in sweep["scene"].values.astype(str) if "scene" in sweep.dims else []:
        s = sweep.sel(scene=name)
        if regime is not None and str(s["regime"].values) != regime:
            continue
        if vibrated is not None and (float(s["gamma"]) > 0) != vibrated:
            continue
        if lambda_over_d is not None and not math.isclose(float(s["lambda_over_d"]),
                                                          lambda_over_d):
            continue
        idx.append(str(name))
    return idx


def _of(ds: xr.Dataset, var: str, names: Sequence[str]) -> np.ndarray:
    """``var`` of the scenes ``names`` (by name), as numbers."""
    return ds[var].sel(scene=list(names)).values.astype(float)


def _meta(sweep: xr.Dataset, i: str) -> dict[str, Any]:
    s = sweep.sel(scene=i)
    return {"scene": str(s["scene"].values), "theta": float(s["theta"]),
            "n_paper": int(s["n_paper"]), "gamma": float(s["gamma"]),
            "lambda_over_d": float(s["lambda_over_d"]), "steady": bool(int(s["steady"])),
            "steady_reason": str(s["steady_reason"].values) if "steady_reason" in s else "",
            "h_over_d": float(s["h_over_d"]),
            "n_sim": int(s["n_beads"] if "n_beads" in s else s["N"]),
            "duplicate": _duplicated(sweep, i)}


def _duplicated(sweep: xr.Dataset, i: str) -> bool:
    """Another scene has the same (theta, Table 2 N, Gamma, lambda/d) as scene i."""
    cols = ("theta", "n_paper", "gamma", "lambda_over_d")
    keys = np.round(np.stack([sweep[c].values.astype(float) for c in cols], axis=-1), 9)
    mine = np.round([float(sweep[c].sel(scene=i)) for c in cols], 9)
    return int(np.sum(np.all(keys == mine, axis=-1))) > 1


def _scene_cond(m: dict[str, Any]) -> Condition:
    """Scene condition; the simulated N is added when another scene shares the Table 2 N."""
    cond = scene_condition(m["theta"], m["n_paper"], m["gamma"], m["lambda_over_d"],
                           unsteady=not m["steady"])
    return cond.with_items(n_sim=int(m["n_sim"])) if m["duplicate"] else cond


def _split_steady(sweep: xr.Dataset, idx: Sequence[str], include_unsteady: bool
                  ) -> tuple[list[str], dict[str, Any]]:
    """Scenes entering a multi-scene fit, and the extras that say which were left out."""
    unsteady = [i for i in idx if not bool(int(sweep["steady"].sel(scene=i)))]
    names = list(unsteady)
    if include_unsteady:
        return list(idx), {"n_unsteady_included": len(unsteady), "unsteady_included": names}
    return ([i for i in idx if i not in unsteady],
            {"n_excluded_unsteady": len(unsteady), "excluded_unsteady": names})


def _with_exclusions(fit: FitResult, key: str, info: dict[str, Any], **extra: Any) -> FitResult:
    """Tag a multi-scene fit; a failure also says how many unsteady scenes were left out."""
    fit = _tag(fit, key, **info, **extra)
    n = info.get("n_excluded_unsteady", 0)
    if not fit.converged and n:
        fit = dataclasses.replace(fit, message=f"{fit.message} ({n} unsteady scene(s) "
                                  "excluded)")
    return fit


def _profile(sweep: xr.Dataset, i: str, var: str, zmin: float = 0.0,
             zmax: float | None = None, strict_min: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(z/d, values) of scene i between zmin < z/d <= zmax (zmax default h/d)."""
    z = sweep["z_over_d"].values.astype(float)
    y = sweep[var].sel(scene=i).values.astype(float)
    h = float(sweep["h_over_d"].sel(scene=i))
    top = h if zmax is None else zmax
    keep = (z > zmin if strict_min else z >= zmin) & (z <= top) & np.isfinite(y)
    return z[keep], y[keep]


# -------------------------------------------------------------------------------- Eq. 1
def _hstop_groups(hstop: xr.Dataset) -> list[tuple[float, float, np.ndarray]]:
    gam = hstop["gamma"].values.astype(float)
    lam = hstop["lambda_over_d"].values.astype(float)
    keys = sorted({(round(g, 9), round(l, 9)) for g, l in zip(gam, lam)})
    return [(g, l, np.where(np.isclose(gam, g) & np.isclose(lam, l))[0]) for g, l in keys]


def _kinds(hstop: xr.Dataset) -> np.ndarray:
    return np.asarray([str(k) for k in hstop["kind"].values])


#: the h_stop heights Eq. 1 is fitted on: the measured free surface (what every other law's
#: h is) and the paper's N-based height (condition ``height=N``, its own definition)
HSTOP_HEIGHTS = {"measured": ("h_stop_over_d", "half_width_over_d"),
                 "N": ("h_stop_nominal_over_d", "half_width_nominal_over_d")}


def flow_rule_fits(hstop: xr.Dataset | None, height: str = "measured",
                   hstop_file: str = "hstop/hstop.nc") -> list[Pair]:
    """Eq. 1 for every (Γ, λ/d) of the h_stop dataset (kind "value" only), then Eq. 1 with
    the bounds as censored points (``eq1_censored``, condition ``"eq1=censored, gamma=<Γ>,
    lambda_over_d=<λ/d>"``) for the same groups.

    ``height``: ``"measured"`` (the free surface) or ``"N"`` (the N-based height of
    :data:`HSTOP_HEIGHTS`; its conditions carry ``height=N``). Without N-based heights (the
    bisection protocol's chains) the ``"N"`` fits are empty.

    Condition ``"gamma=<Γ>, lambda_over_d=<λ/d>"``; ``extra`` holds ``gamma``,
    ``lambda_over_d``, ``n_bounds_excluded``, ``n_angles`` (angles tested) and
    ``grid_limited`` (True when the grid tests fewer angles than Eq. 1 needs, 4: a fit the
    grid cannot make, whatever the data: not applicable to this grid). Without an h_stop
    case the study's grid has no chain: Eq. 1 is not applicable, and the message names the
    study's ``hstop_file``, which it does not make.
    """
    h_var, hw_var = HSTOP_HEIGHTS[height]
    # the condition names the N-based height only (the measured one is every law's h)
    extra_items = {} if height == "measured" else {"height": height}
    why = None
    if hstop is None or "case" not in hstop.dims or hstop.sizes["case"] == 0:
        why = (f"{NA}no h_stop chain in the study's grid, so no {hstop_file} (hstop.grid or "
               "hstop.rows: all adds chains)")
    if why is not None:
        cond = Condition(**extra_items, gamma=0.0, lambda_over_d=paper.LAMBDA_OVER_D)
        return [(cond, _fail("eq1", why, gamma=0.0, lambda_over_d=paper.LAMBDA_OVER_D,
                             n_bounds_excluded=0, height=height))]
    missing = None  # the data lack this height (where the grid could feed the law)
    if h_var not in hstop or not np.isfinite(hstop[h_var].values.astype(float)).any():
        missing = ("no N-based h_stop in the h_stop data (chains of the bisection protocol; "
                   "hstop.protocol: step_down measures it)")
    kinds = _kinds(hstop)
    out, censored = [], []
    need = len(laws.law("eq1").params) + 1
    for g, lam, idx in _hstop_groups(hstop):
        case = hstop.isel(case=idx)
        kind = kinds[idx]

        def of(k: str, var: str) -> np.ndarray:
            return case[var].where(xr.DataArray(kind == k, dims="case"), drop=True
                                   ).values.astype(float)

        theta = of("value", "theta")
        h = err = None  # read only where the data have this height
        if missing is None:
            h, err = of("value", h_var), of("value", hw_var)
            if not (err.size and np.all(np.isfinite(err) & (err > 0))):
                err = None  # unweighted unless every point has a positive half width
        n_angles = int(np.unique(case["theta"].values).size)
        info = {"gamma": g, "lambda_over_d": lam, "n_angles": n_angles,
                "grid_limited": n_angles < need, "height": height}
        cond = Condition(**extra_items, gamma=g, lambda_over_d=lam)
        if info["grid_limited"]:
            why = (f"{NA}{n_angles} angle(s) tested at Γ = {g:g}, λ/d = {lam:g}; Eq. 1 "
                   f"needs at least {need}")
            fit = _fail("eq1", why, int(theta.size))
            fc = _fail("eq1_censored", why, int(theta.size))
        elif missing is not None:
            fit, fc = _fail("eq1", missing), _fail("eq1_censored", missing)
        else:
            fit = fits.fit_flow_rule(theta, h, err)
            fc = fits.fit_flow_rule_censored(
                theta, h, err, of("upper_bound", "theta"), of("upper_bound", h_var),
                of("lower_bound", "theta"), of("lower_bound", h_var),
                of("upper_bound", hw_var), of("lower_bound", hw_var))
        out.append((cond, _tag(fit, "eq1", n_bounds_excluded=int(idx.size - theta.size),
                               **info)))
        censored.append((Condition(eq1="censored", **extra_items, gamma=g, lambda_over_d=lam),
                         _tag(fc, "eq1_censored", **info)))
    return out + censored


def theta_c_fit(eq1: Sequence[Pair]) -> FitResult:
    """The Γ = 0 flow-rule fit at d/λ = 1/3 (or the only Γ = 0 one); a failed result if
    there is none. Its θ1 is θc when it converged."""
    nv = [f for _, f in eq1 if f.extra.get("key") == "eq1" and same(f.extra.get("gamma"), 0.0)
          and f.extra.get("height", "measured") == "measured"]  # the scenes' h is measured
    pick = [f for f in nv if same(f.extra.get("lambda_over_d"), paper.LAMBDA_OVER_D)]
    pick = pick or nv
    if not pick:
        return _fail("eq1", f"{NA}no Γ = 0 h_stop chain in the study's grid", gamma=0.0,
                     lambda_over_d=paper.LAMBDA_OVER_D)
    return pick[0]


def _theta_c_why(nv: FitResult) -> str:
    """Why θc is missing: not applicable when the Γ = 0 flow rule is, else a failure."""
    if applicable.is_not_applicable(nv.message):
        return f"{NA}θc needs the Γ = 0 flow rule (Eq. 1), {applicable.why(nv.message)}"
    return f"θc unavailable: the Γ = 0 flow-rule fit failed ({nv.message})"


# -------------------------------------------------------------------------------- Eqs. 5-6
def froude_table(sweep: xr.Dataset, nv: FitResult) -> xr.Dataset:
    """Per gravity scene: h_stop_NV/d, h_stop^eff/d, h/h_stop^eff, Fr = v/sqrt(gh),
    Fr_s = v_s/sqrt(gh), v/v_s (NaN everywhere when the Γ = 0 fit failed).

    h_stop_NV(θ) is Eq. 1 with the Γ = 0 parameters at the scene's θ (NaN for θ <= θ1, not
    positive for θ >= θ2: the Froude fits leave both out), h_stop^eff = h_stop_NV × d/λ.
    """
    idx = _scenes(sweep, regime="gravity")
    sub = sweep.sel(scene=idx)
    theta = sub["theta"].values.astype(float)
    if nv.converged:
        hnv = fits.flow_rule_hstop(theta, nv.value("theta1_deg"), nv.value("theta2_deg"),
                                   nv.value("L"))
    else:
        hnv = np.full(theta.shape, np.nan)
    heff = hnv / sub["lambda_over_d"].values.astype(float)
    h = sub["h"].values.astype(float)
    gh = np.sqrt(G * h)
    with np.errstate(all="ignore"):
        data = {
            "h_stop_nv_over_d": (hnv, "h_stop_NV(theta)/d from the Gamma = 0 flow rule"),
            "h_stop_eff_over_d": (heff, "h_stop_eff/d = h_stop_NV/d x d/lambda"),
            "h_over_h_stop_eff": (sub["h_over_d"].values / heff, "h / h_stop_eff"),
            "h_over_h_stop_nv": (sub["h_over_d"].values / hnv, "h / h_stop_NV"),
            "froude": (sub["v_mean"].values / gh, "Fr = v / sqrt(g h)"),
            "surface_froude": (sub["v_s"].values / gh, "v_s / sqrt(g h)"),
            "v_over_vs": (sub["v_mean"].values / sub["v_s"].values, "v / v_s"),
        }
    ds = xr.Dataset({k: ("scene", np.asarray(v, float), {"units": "1", "long_name": ln})
                     for k, (v, ln) in data.items()},
                    coords={c: sub[c] for c in ("scene", "theta", "n_paper", "gamma",
                                                "lambda_over_d")})
    ds["steady"] = sub["steady"]
    d = float(sweep.attrs["d"])
    ds["flowing"] = ("scene", (sub["v_mean"].values / velocity_scale(d)
                               >= FLOWING_V_OVER_SQRT_GD).astype(int),
                     {"units": "1", "long_name": f"v / sqrt(gd) >= {FLOWING_V_OVER_SQRT_GD:g}"})
    ds["above_h_stop"] = ("scene", (sub["h_over_d"].values > hnv).astype(int),
                          {"units": "1", "long_name": "h > h_stop_NV(theta)"})
    return ds


_EFF_KEYS = ("eq6_surface", "eq6_beta", "eq6_direct")


def _froude_failed(msg: str) -> list[Pair]:
    cond = Condition(regime="gravity")
    out = [(cond, _fail("eq5", msg)), (cond, _fail("eq6_ratio", msg))]
    for tok, _ in HSTOP_EFF:
        out += [(cond.with_items(hstop_eff=tok), _fail(k, msg, hstop_eff=tok))
                for k in _EFF_KEYS]
    return out


def _froude_fits(sweep: xr.Dataset, nv: FitResult, include_unsteady: bool) -> list[Pair]:
    cond = Condition(regime="gravity")
    if applicable.is_not_applicable(nv.message):
        return _froude_failed(f"{NA}h_stop_NV needs the Γ = 0 flow rule (Eq. 1), "
                              f"{applicable.why(nv.message)}")
    short = _short("eq5", len(_scenes(sweep, regime="gravity")), "gravity-driven scene(s)")
    if short:
        return _froude_failed(short)
    if not nv.converged:
        return _froude_failed(f"h_stop_NV unavailable: the Γ = 0 flow-rule fit failed "
                              f"({nv.message})")
    ft = froude_table(sweep, nv)
    idx = list(ft["scene"].values.astype(str))

    def at(var: str, i: str) -> float:
        return float(ft[var].sel(scene=i))

    unsteady = [i for i in idx if not bool(int(at("steady", i)))]
    names = list(unsteady)
    if include_unsteady:
        use, info = idx, {"n_unsteady_included": len(unsteady), "unsteady_included": names}
    else:
        use = [i for i in idx if i not in unsteady]
        info = {"n_excluded_unsteady": len(unsteady), "excluded_unsteady": names}
    below = [i for i in use if not np.isfinite(at("h_stop_nv_over_d", i))]
    use = [i for i in use if i not in below]
    info["n_excluded_theta_below_theta1"] = len(below)
    # at or beyond the fit's theta2, Eq. 1 gives h_stop_NV <= 0: no h / h_stop to scale by
    above = [i for i in use if not at("h_stop_nv_over_d", i) > 0]
    use = [i for i in use if i not in above]
    info["n_excluded_theta_above_theta2"] = len(above)
    info["excluded_theta_above_theta2"] = list(above)
    still = [i for i in use if not int(at("flowing", i))]
    use = [i for i in use if i not in still]
    info["n_excluded_not_flowing"] = len(still)
    info["excluded_not_flowing"] = list(still)
    thin = [i for i in use if not int(at("above_h_stop", i))]
    use = [i for i in use if i not in thin]
    info["n_excluded_h_below_h_stop"] = len(thin)
    info["excluded_h_below_h_stop"] = list(thin)
    f = ft.sel(scene=use)
    ratio = fits.fit_velocity_ratio(f["froude"], f["surface_froude"])
    out = [(cond, _with_exclusions(fits.fit_pouliquen(f["h_over_h_stop_nv"], f["froude"]),
                                   "eq5", info)),
           (cond, _with_exclusions(ratio, "eq6_ratio", info))]
    for tok, _ in HSTOP_EFF:
        x = f["h_over_h_stop_eff"] if tok == "nv_x_d_over_lambda" else f["h_over_h_stop_nv"]
        surf = fits.fit_froude_surface(x, f["surface_froude"])
        res = {"eq6_surface": surf,
               "eq6_beta": fits.beta_tilde_from_surface(surf, ratio),
               "eq6_direct": fits.fit_beta_tilde(x, f["froude"])}
        out += [(cond.with_items(hstop_eff=tok),
                 _with_exclusions(res[k], k, info, hstop_eff=tok)) for k in _EFF_KEYS]
    return out


# -------------------------------------------------------------------------------- Fig. 6
def _gamma_c_fit(hstop: xr.Dataset | None, nv: FitResult) -> Pair:
    cond = Condition({"theta/theta_c": paper.THETA_C_RATIO})
    lam_c = float(nv.extra.get("lambda_over_d", paper.LAMBDA_OVER_D))
    n_gammas, n_cases = applicable.largest_gamma_set(hstop, lam_c)
    need = applicable.need("gamma_c")
    if n_gammas < 2 or n_cases < need:
        return cond, _fail("gamma_c", f"{NA}at most {n_gammas} Γ value(s) and {n_cases} "
                           f"h_stop case(s) at one angle (λ/d = {lam_c:g}) in the grid; "
                           f"Fig. 6 needs at least 2 Γ and {need} cases")
    if not nv.converged or hstop is None:
        return cond, _fail("gamma_c", _theta_c_why(nv))
    theta_c = nv.value("theta1_deg")
    lam = hstop["lambda_over_d"].values.astype(float)
    kinds = _kinds(hstop)
    ok = np.isclose(lam, float(nv.extra.get("lambda_over_d", paper.LAMBDA_OVER_D)))
    theta = hstop["theta"].values.astype(float)
    angles = np.unique(theta[ok])
    if not angles.size:
        return cond, _fail("gamma_c", "no h_stop case at d/λ of the θc fit")
    best = float(angles[np.argmin(np.abs(angles / theta_c - paper.THETA_C_RATIO))])
    ratio = best / theta_c
    extra = {"theta_deg": best, "theta_over_theta_c": ratio, "theta_c_deg": theta_c}
    if abs(ratio - paper.THETA_C_RATIO) > laws.THETA_C_RATIO_TOL:
        return cond, _fail("gamma_c", f"no h_stop angle near θ/θc = {paper.THETA_C_RATIO:g}: "
                           f"nearest θ = {best:g}° gives θ/θc = {ratio:.3f} (θc = "
                           f"{theta_c:.2f}°)", **extra)
    sel = ok & np.isclose(theta, best)
    val = sel & (kinds == "value")
    cases = hstop.isel(case=np.flatnonzero(val))
    err = cases["half_width_over_d"].values.astype(float)
    if not (err.size and np.all(np.isfinite(err) & (err > 0))):
        err = None
    fit = fits.fit_gamma_c(cases["gamma"].values, cases["h_stop_over_d"].values, err)
    return cond, _tag(fit, "gamma_c", n_bounds_excluded=int(sel.sum() - val.sum()), **extra)


# -------------------------------------------------------------------------------- gravity
def _packing_fit(sweep: xr.Dataset, nv: FitResult, include_unsteady: bool) -> Pair:
    """Eq. 2 over the gravity scenes at the d/λ of the θc fit."""
    lam_c = float(nv.extra.get("lambda_over_d", paper.LAMBDA_OVER_D))
    idx, info = _split_steady(sweep, _scenes(sweep, regime="gravity", lambda_over_d=lam_c),
                              include_unsteady)
    cond = Condition(regime="gravity", lambda_over_d=lam_c)
    short = _short("eq2", len(idx) + info.get("n_excluded_unsteady", 0),
                   f"gravity-driven scene(s) at λ/d = {lam_c:g}")
    if short or not nv.converged:
        return cond, _fail("eq2", short or _theta_c_why(nv), **info)
    theta_c = nv.value("theta1_deg")
    fit = fits.fit_packing_fraction(_of(sweep, "theta", idx), _of(sweep, "phi_bulk", idx),
                                    theta_c)
    return cond, _with_exclusions(fit, "eq2", info, theta_c_deg=theta_c)


def _excluded(key: str, cond: Condition, m: dict[str, Any], **extra: Any) -> Pair:
    """A per-scene fit of an unsteady scene, reported as left out."""
    return cond, _fail(key, f"excluded: scene not steady ({m['steady_reason']})",
                       scene=m["scene"], **extra)


def _profile_fits(sweep: xr.Dataset, i: str, include_unsteady: bool) -> list[Pair]:
    """Eq. 4 (Bagnold), the linear profile and their R² for gravity scene i."""
    m = _meta(sweep, i)
    cond = _scene_cond(m)
    if not m["steady"] and not include_unsteady:
        return [_excluded(k, cond, m) for k in ("eq4_bagnold", "eq4_linear", "eq4_r2")]
    z, v = _profile(sweep, i, "vx")
    v = v / velocity_scale(float(sweep.attrs["d"]))
    bag = fits.fit_bagnold(z, v, m["h_over_d"])
    lin = fits.fit_linear_profile(z, v)
    better = fits.better_profile(bag, lin)
    r2 = FitResult(name=laws.law("eq4_r2").name,
                   params={"r2_bagnold": bag.r2 if bag.converged else math.nan,
                           "r2_linear": lin.r2 if lin.converged else math.nan},
                   stds={"r2_bagnold": math.nan, "r2_linear": math.nan},
                   converged=bag.converged or lin.converged,
                   message="" if (bag.converged or lin.converged) else
                   f"both profile fits failed ({bag.message}; {lin.message})",
                   n_points=max(bag.n_points, lin.n_points),
                   extra={"better": better, "r2_adjusted_bagnold": bag.r2_adjusted,
                          "r2_adjusted_linear": lin.r2_adjusted})
    return [(cond, _tag(f, k, scene=m["scene"], better=better))
            for k, f in (("eq4_bagnold", bag), ("eq4_linear", lin), ("eq4_r2", r2))]


def gravity_fits(sweep: xr.Dataset, hstop: xr.Dataset | None, nv: FitResult,
                 include_unsteady: bool = False) -> list[Pair]:
    """The gravity-driven regime: Eq. 2, Eq. 4 per scene, Eqs. 5-6 and Γc (Fig. 6)."""
    pairs = [_packing_fit(sweep, nv, include_unsteady)]
    for i in _scenes(sweep, regime="gravity"):
        pairs += _profile_fits(sweep, i, include_unsteady)
    pairs += _froude_fits(sweep, nv, include_unsteady)
    pairs.append(_gamma_c_fit(hstop, nv))
    return pairs


# -------------------------------------------------------------------------------- vibration
def _bulk_phi_fit(sweep: xr.Dataset, use: Sequence[str]) -> FitResult:
    """Fig. 8d: the mean bulk φ of the scenes ``use`` with its standard error."""
    name = laws.law("phi_bulk").name
    phis = _of(sweep, "phi_bulk", use)
    phis = phis[np.isfinite(phis)]
    if phis.size < 2:
        return failed(name, ["phi_bulk"], f"too few points: {phis.size} scene(s) with a bulk "
                      "phi, need at least 2", phis.size)
    return FitResult(name=name, params={"phi_bulk": float(phis.mean())},
                     stds={"phi_bulk": float(phis.std(ddof=1) / math.sqrt(phis.size))},
                     converged=True, n_points=int(phis.size),
                     extra={"space": "linear", "n_free": 1})


def _temperature_fit(sweep: xr.Dataset, i: str, var: str, H: float) -> FitResult:
    """Eq. 10 of scene i on its bulk bins for the temperature ``var``."""
    if var not in sweep:
        return _fail("eq10", f"no {var} in the sweep dataset (made before granflow had it: "
                     "re-reduce the scenes)")
    zt, T = _profile(sweep, i, var, zmin=EQ10_BED_MARGIN_D, zmax=H - EQ10_SURFACE_MARGIN_D,
                     strict_min=False)
    f10 = fits.fit_temperature_decay(zt, T)
    return dataclasses.replace(f10, extra={**f10.extra, "z_window": [
        EQ10_BED_MARGIN_D, H - EQ10_SURFACE_MARGIN_D]})


def _envelope_fit(sweep: xr.Dataset, i: str, H: float) -> FitResult:
    """Eq. 12 of scene i: the v_y envelope over 0 < z <= h, clear of its noise floor."""
    vyp = sweep["vy_phase"].sel(scene=i) / velocity_scale(float(sweep.attrs["d"]))
    vyp = vyp.dropna("phase", how="all").transpose("phase", "z")
    zz = sweep["z_over_d"].values
    keep = (zz > 0) & (zz <= H)
    return fits.fit_vy_envelope_clear(vyp.isel(z=np.flatnonzero(keep)).values
                                      if vyp.sizes["phase"] else
                                      np.empty((0, keep.sum())), zz[keep])


def _vibrated_scene_fits(sweep: xr.Dataset, i: str, include_unsteady: bool
                         ) -> tuple[list[Pair], dict[str, FitResult] | None]:
    """Eq. 7 (with and without slip), Eq. 10 (both temperatures) and Eq. 12 of scene i;
    the fits by key (None for a scene left out)."""
    m = _meta(sweep, i)
    c = _scene_cond(m)
    if not m["steady"] and not include_unsteady:
        out = [_excluded(k, c, m) for k in ("eq7", "eq7_slip")]
        out += [_excluded("eq10", c.with_items(T=tname), m, temperature=tname)
                for tname, _ in TEMPERATURES]
        return out + [_excluded("eq12", c, m)], None
    H = m["h_over_d"]
    z, v = _profile(sweep, i, "vx")
    v = v / velocity_scale(float(sweep.attrs["d"]))
    rng = {"z_window": [float(z.min()) if z.size else math.nan, H]}
    f7 = fits.fit_exponential_profile(z, v, H)
    f7s = fits.fit_exponential_profile_slip(z, v, H)
    per = {"eq7": dataclasses.replace(f7, extra={**f7.extra, **rng}),
           "eq7_slip": dataclasses.replace(f7s, extra={**f7s.extra, **rng}),
           "eq12": _envelope_fit(sweep, i, H)}
    out = [(c, _tag(per[k], k, scene=m["scene"], H_over_d=H)) for k in ("eq7", "eq7_slip")]
    for tname, var in TEMPERATURES:
        out.append((c.with_items(T=tname), _tag(_temperature_fit(sweep, i, var, H), "eq10",
                                                scene=m["scene"], H_over_d=H,
                                                temperature=tname)))
    out.append((c, _tag(per["eq12"], "eq12", scene=m["scene"], H_over_d=H)))
    return out, per


def _eq9_fit(sweep: xr.Dataset, use: Sequence[str], var: str, tname: str,
             info: dict[str, Any]) -> FitResult:
    """Eq. 9 over the scenes ``use``, bulk bins, T and shear rate joined by z."""
    if var not in sweep:
        return _fail("eq9", f"no {var} in the sweep dataset (made before granflow had it: "
                     "re-reduce the scenes)", temperature=tname)
    d = float(sweep.attrs["d"])
    tscale, sscale = temperature_scale(d), shear_rate_scale(d)
    try:
        Ts, Ss = [], []
        for i in use:
            _, T, s = bulk_pairs(sweep, i, var)
            Ts.append(T / tscale)
            Ss.append(s / sscale)
        f9 = fits.fit_shear_rate_temperature(np.concatenate(Ts) if Ts else [],
                                             np.concatenate(Ss) if Ss else [])
    except BinMismatchError as err:
        f9 = _fail("eq9", str(err))
    return _with_exclusions(f9, "eq9", info, temperature=tname,
                            z_window=[EQ10_BED_MARGIN_D, f"h - {EQ10_SURFACE_MARGIN_D:g}"])


def _power_law_fits(sweep: xr.Dataset, th: float, use: Sequence[str],
                    per: dict[str, dict[str, FitResult]], f9s: dict[str, FitResult],
                    info: dict[str, Any]) -> list[Pair]:
    """Fig. 10: ξ/d (Eq. 7, with and without slip) and δ/(βd) against Γ."""
    cond = Condition(theta=th)
    ok = [i for i in use if i in per]
    n_of = {i: int(sweep["n_paper"].sel(scene=i)) for i in ok}
    ns = set(n_of.values())
    kept = [i for i in ok if n_of[i] not in paper.XI_EXCLUDED_N] \
        if ns - set(paper.XI_EXCLUDED_N) else ok
    left = sorted({n_of[i] for i in ok if i not in kept})
    pairs = []
    for key, k7, pname, c_xi in (("xi_power", "eq7", "xi_over_d", cond),
                                 ("xi_power_slip", "eq7_slip", "xi_slip_over_d",
                                  cond.with_items(eq7="slip"))):
        conv = [i for i in kept if per[i][k7].converged]
        fxi = fits.fit_xi_power_law(_of(sweep, "gamma", conv),
                                    [per[i][k7].value(pname) for i in conv],
                                    [per[i][k7].std(pname) for i in conv])
        if key == "xi_power_slip":
            fxi = _renamed(fxi, key)
        pairs.append((c_xi, _with_exclusions(fxi, key, info, n_paper_left_out=left,
                                             n_eq7_failed=len(kept) - len(conv))))
    for tname, f9 in f9s.items():
        cond_d = cond.with_items(quantity="delta_over_beta_d", T=tname)
        if not f9.converged:
            fdl = _fail("delta_power", f"β unavailable: the Eq. 9 fit failed ({f9.message})")
        else:
            beta = f9.value("beta")
            conv12 = [i for i in kept if per[i]["eq12"].converged]
            dl = [per[i]["eq12"].value("delta_over_d") / beta for i in conv12]
            dle = [per[i]["eq12"].std("delta_over_d") / beta for i in conv12]
            fdl = _renamed(fits.fit_xi_power_law(_of(sweep, "gamma", conv12), dl, dle),
                           "delta_power")
            fdl = _with_exclusions(fdl, "delta_power", info, beta=beta, n_paper_left_out=left)
        pairs.append((cond_d, _tag(fdl, "delta_power", temperature=tname)))
    return pairs


def _vibration_not_applicable(message: str, theta: float | None = None) -> list[Pair]:
    """The laws over the vibrated scenes of one angle (Fig. 8d, Eq. 9, Fig. 10) when the
    grid cannot feed them: one not-applicable fit each, at ``theta`` (default the paper's
    20°)."""
    th = paper.VIBRATION_THETA if theta is None else theta
    out = [(Condition(theta=th), _fail("phi_bulk", message))]
    out += [(Condition(theta=th, T=t), _fail("eq9", message, temperature=t))
            for t, _ in TEMPERATURES]
    out += [(Condition(theta=th), _fail("xi_power", message)),
            (Condition(theta=th, eq7="slip"), _fail("xi_power_slip", message))]
    out += [(Condition(theta=th, quantity="delta_over_beta_d", T=t),
             _fail("delta_power", message, temperature=t)) for t, _ in TEMPERATURES]
    return out


def vibration_fits(sweep: xr.Dataset, include_unsteady: bool = False) -> list[Pair]:
    """The vibration-driven regime, per θ: Fig. 8d, Eqs. 7, 10, 12 per scene, Eq. 9 and
    Fig. 10."""
    vib_all = _scenes(sweep, regime="vibration", vibrated=True)
    thetas = sorted({float(sweep["theta"].sel(scene=i)) for i in vib_all})
    if not thetas:
        return _vibration_not_applicable(
            f"{NA}no vibrated scene (Γ > 0) of the vibration-driven regime in the study's "
            f"grid, at θ = {paper.VIBRATION_THETA:g}° or any other angle")
    pairs: list[Pair] = []
    for th in thetas:
        group = [i for i in vib_all if math.isclose(float(sweep["theta"].sel(scene=i)), th)]
        use, info = _split_steady(sweep, group, include_unsteady)
        short = _short("phi_bulk", len(group), f"vibrated scene(s) at θ = {th:g}°")
        pairs.append((Condition(theta=th), _with_exclusions(
            _fail("phi_bulk", short) if short else _bulk_phi_fit(sweep, use), "phi_bulk",
            info)))
        per: dict[str, dict[str, FitResult]] = {}
        for i in group:
            out, fitted = _vibrated_scene_fits(sweep, i, include_unsteady)
            pairs += out
            if fitted is not None:
                per[i] = fitted
        f9s = {}
        for tname, var in TEMPERATURES:
            f9s[tname] = _eq9_fit(sweep, use, var, tname, info)
            pairs.append((Condition(theta=th, T=tname), f9s[tname]))
        short = _power_law_short(sweep, group, th)
        if short:
            pairs += [p for p in _vibration_not_applicable(short, th)
                      if p[1].extra["key"] in ("xi_power", "xi_power_slip", "delta_power")]
        else:
            pairs += _power_law_fits(sweep, th, use, per, f9s, info)
    return pairs


def _power_law_short(sweep: xr.Dataset, group: Sequence[str], th: float) -> str:
    """The not-applicable message of Fig. 10's power laws at θ when the grid's vibrated
    scenes there (the paper's left-out N excepted when other N exist) span fewer than 2 Γ
    or number fewer than the law's parameters + 1; else ""."""
    n_of = {i: int(sweep["n_paper"].sel(scene=i)) for i in group}
    kept = [i for i in group if n_of[i] not in paper.XI_EXCLUDED_N] \
        if set(n_of.values()) - set(paper.XI_EXCLUDED_N) else list(group)
    gammas = {round(float(sweep["gamma"].sel(scene=i)), 9) for i in kept}
    need = applicable.need("xi_power")
    if len(gammas) >= 2 and len(kept) >= need:
        return ""
    return (f"{NA}{len(gammas)} Γ value(s) and {len(kept)} vibrated scene(s) at θ = {th:g}° "
            f"in the grid; Fig. 10's power law needs at least 2 Γ and {need} scenes")


# -------------------------------------------------------------------------------- main
def analyse(sweep: xr.Dataset | None, hstop: xr.Dataset | None = None, *,
            include_unsteady: bool = False, hstop_file: str = "hstop/hstop.nc") -> list[Pair]:
    """Every fit of the paper, in the paper's order, as ``(condition, FitResult)`` pairs,
    then those of the laws registered with their own rule (:func:`granflow.analysis.laws.
    extra_laws`).

    Parameters
    ----------
    sweep : xarray.Dataset or None
        The sweep dataset (:mod:`granflow.reduce.collect`); None or no scene gives failed fits.
    hstop : xarray.Dataset, optional
        The h_stop dataset (module docstring).
    include_unsteady : bool
        Fit unsteady scenes too (flagged) instead of excluding them.
    hstop_file : str
        The study's h_stop dataset, as messages name it (``results/study~NAME/hstop/
        hstop.nc``).

    Returns
    -------
    list of (Condition, FitResult)
        A law the grid cannot feed is a fit whose message starts with
        :data:`granflow.analysis.applicable.PREFIX` (not applicable, not failed).
    """
    if sweep is None or sweep.sizes.get("scene", 0) == 0:
        sweep = None
    pairs: list[Pair] = flow_rule_fits(hstop, hstop_file=hstop_file)
    nv = theta_c_fit(pairs)
    pairs += flow_rule_fits(hstop, height="N", hstop_file=hstop_file)
    if sweep is None:
        msg = f"{NA}no scene in the study's grid"
        pairs.append((Condition(regime="gravity"), _fail("eq2", msg)))
        pairs += _froude_failed(msg)
        pairs.append(_gamma_c_fit(hstop, nv))
        pairs += [(Condition(regime="vibration"), _fail(k, msg))
                  for k in ("phi_bulk", "xi_power", "eq9")]
    else:
        pairs += gravity_fits(sweep, hstop, nv, include_unsteady)
        pairs += vibration_fits(sweep, include_unsteady)
    for lw in laws.extra_laws():
        pairs += [(Condition.parse(c), _tag(f, lw.key))
                  for c, f in lw.analyse(sweep, hstop, list(pairs))]
    return pairs


class BinMismatchError(ValueError):
    """T and the shear rate of a scene do not share their bins (names the scene and z)."""


def bulk_pairs(sweep: xr.Dataset, i: str, temperature: str = "T"
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(z/d, T, γ̇) of the scene named i on its bulk bins, joined by z (Eq. 9's points).

    The bulk is 1 d <= z <= h − 2 d (as Eq. 10). Every bin there must carry both a finite T
    and a finite γ̇; a bin with only one of them raises :class:`BinMismatchError` naming
    the scene and the heights, never dropped silently.
    """
    z = sweep["z_over_d"].values.astype(float)
    h = float(sweep["h_over_d"].sel(scene=i))
    T = sweep[temperature].sel(scene=i).values.astype(float)
    s = sweep["shear_rate"].sel(scene=i).values.astype(float)
    band = (z >= EQ10_BED_MARGIN_D) & (z <= h - EQ10_SURFACE_MARGIN_D)
    ft, fs = np.isfinite(T) & band, np.isfinite(s) & band
    if np.any(ft != fs):
        bad = z[ft != fs]
        raise BinMismatchError(
            f"scene {i}: {temperature} and shear_rate do not line up "
            f"in the bulk ({EQ10_BED_MARGIN_D:g} <= z/d <= h/d - {EQ10_SURFACE_MARGIN_D:g}): "
            f"only one of them at z/d = {', '.join(f'{v:.3g}' for v in bad[:6])}")
    keep = ft & fs
    return z[keep], T[keep], s[keep]


def _seeds(ds: xr.Dataset | None, dim: str) -> np.ndarray | None:
    """The seed of each entry of ``dim`` (None without a seed coordinate on it)."""
    if ds is None or dim not in ds.dims or "seed" not in ds.coords or ds["seed"].dims != (dim,):
        return None
    return ds["seed"].values.astype(np.int64)


def _recorded_seed(sweep: xr.Dataset | None) -> int:
    """The one seed the sweep's provenance records for all its scenes, else SEED_UNKNOWN."""
    try:
        prov = json.loads((sweep.attrs if sweep is not None else {}).get(
            "scene_provenance", "{}"))
        seeds = {int(p["seed"]) for p in prov.values() if p.get("seed") is not None}
    except (TypeError, ValueError, KeyError, AttributeError):
        return SEED_UNKNOWN
    return seeds.pop() if len(seeds) == 1 else SEED_UNKNOWN


def realizations(sweep: xr.Dataset | None, hstop: xr.Dataset | None
                 ) -> list[tuple[int, xr.Dataset | None, xr.Dataset | None]]:
    """``(seed, sweep, hstop)`` of every realization: the scenes and h_stop cases of one
    seed (the ``seed`` coordinate). A dataset without a seed coordinate is one realization,
    joined to the other's first seed; a seed one dataset lacks has None there."""
    ss, hs = _seeds(sweep, "scene"), _seeds(hstop, "case")
    labels = sorted(set(ss.tolist() if ss is not None else []) |
                    set(hs.tolist() if hs is not None else []))
    if not labels:
        return [(_recorded_seed(sweep), sweep, hstop)]
    out = []
    for k, seed in enumerate(labels):
        sw = (sweep.isel(scene=np.flatnonzero(ss == seed)) if ss is not None else
              sweep if k == 0 else None)
        hs_k = (hstop.isel(case=np.flatnonzero(hs == seed)) if hs is not None else
                hstop if k == 0 else None)
        if sw is not None and sw.sizes.get("scene", 0) == 0:
            sw = None
        out.append((int(seed), sw, hs_k))
    return out


def _froude_of_seed(sweep: xr.Dataset | None, pairs: Sequence[Pair], seed: int
                    ) -> xr.Dataset | None:
    nv = theta_c_fit([p for p in pairs if p[1].extra.get("key") == "eq1"])
    if not (nv.converged and sweep is not None and sweep.sizes.get("scene", 0)
            and _scenes(sweep, regime="gravity")):
        return None
    ft = froude_table(sweep, nv)
    return ft.assign_coords(seed=("scene", np.full(ft.sizes["scene"], seed, np.int64),
                                  {"long_name": "realization of the scene"}))


def analysis_dataset(sweep: xr.Dataset | None, hstop: xr.Dataset | None = None, *,
                     include_unsteady: bool = False, attrs: dict[str, Any] | None = None,
                     hstop_file: str = "hstop/hstop.nc") -> xr.Dataset:
    """:func:`analyse` of every realization (:func:`realizations`), combined into the fits
    Dataset (:func:`granflow.analysis.fit_store.combine_realizations`), with what the
    figures draw beside the fits: the Eqs. 5-6 table of every realization, Fig. 10's
    points (dimension ``xi_point``) and which fit gives θc."""
    per_seed: dict[int, list[Pair]] = {}
    tables = []
    for seed, sw, hs in realizations(sweep, hstop):
        per_seed[seed] = analyse(sw, hs, include_unsteady=include_unsteady,
                                 hstop_file=hstop_file)
        ft = _froude_of_seed(sw, per_seed[seed], seed)
        if ft is not None:
            tables.append(ft)
    pairs, real = combine_realizations(per_seed)
    nv = theta_c_fit([p for p in pairs if p[1].extra.get("key") == "eq1"])
    index = next((k for k, (_, f) in enumerate(pairs) if f is nv), -1)
    ft = xr.concat(tables, dim="scene") if tables else None
    return fits_dataset(pairs, attrs, froude=ft, theta_c_fit_index=index, realizations=real,
                        xi_points=xi_points_of(per_seed))


def open_hstop(paths) -> xr.Dataset | None:
    """The h_stop dataset among a rule's input ``paths`` (loaded), or None without one."""
    files = [str(p) for p in paths if str(p).endswith("hstop.nc")]
    if not files:
        return None
    with xr.open_dataset(files[0]) as ds:
        return ds.load()
