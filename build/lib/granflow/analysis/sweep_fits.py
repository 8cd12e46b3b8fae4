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
* the vibration-driven regime (Fig. 8d, Eqs. 7, 10, 12, 9, Fig. 10):
  :mod:`granflow.analysis.vibration_fits`;
* a law whose inputs the grid cannot make (no chain, no vibrated scene, fewer grid points
  than its parameters + 1) is not applicable to this grid
  (:mod:`granflow.analysis.applicable`), and so is every law that needs its result.
"""

from __future__ import annotations

import json
import math
from typing import Any, Iterable, Sequence

import numpy as np
import xarray as xr

from granflow.analysis import applicable, fits, laws
from granflow.analysis.applicable import PREFIX as NA
from granflow.analysis.fit_store import (
    SEED_UNKNOWN,
    Pair,
    combine_realizations,
    fits_dataset,
    same,
    xi_points_of,
)
from granflow.analysis.fit_tags import (
    excluded_scene,
    grid_too_small,
    not_made,
    tag_fit,
    with_exclusions,
)
from granflow.analysis.fitting import FitResult
from granflow.analysis.laws import FLOWING_V_OVER_SQRT_GD, flow_rule_hstop
from granflow.analysis.sweep_scenes import (
    condition_of,
    profile_of,
    scene_meta,
    scenes_of,
    split_steady,
    values_at,
)
from granflow.analysis.vibration_fits import vibration_fits
from granflow.core import paper_values as paper
from granflow.core.paper_values import Condition
from granflow.model.scene import G
from granflow.reduce.scaling import velocity_scale

__all__ = ["analyse", "analysis_dataset", "realizations", "HSTOP_EFF", "flow_rule_fits",
           "theta_c_fit", "froude_table", "gravity_fits", "select", "open_hstop"]

#: the two h_stop^eff of Eq. 6: (condition token, factor applied to h_stop_NV)
HSTOP_EFF = (("nv_x_d_over_lambda", "d/lambda"), ("nv", "1"))


def select(pairs: Iterable[Pair], key: str, **match: Any) -> list[Pair]:
    """The pairs whose ``extra["key"]`` is ``key`` and whose extras equal ``match``."""
    out = []
    for cond, fit in pairs:
        if fit.extra.get("key") != key:
            continue
        if all(same(fit.extra.get(k), v) for k, v in match.items()):
            out.append((cond, fit))
    return out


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
        return [(cond, not_made("eq1", why, gamma=0.0, lambda_over_d=paper.LAMBDA_OVER_D,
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
            fit = not_made("eq1", why, int(theta.size))
            fc = not_made("eq1_censored", why, int(theta.size))
        elif missing is not None:
            fit, fc = not_made("eq1", missing), not_made("eq1_censored", missing)
        else:
            fit = fits.fit_flow_rule(theta, h, err)
            fc = fits.fit_flow_rule_censored(
                theta, h, err, of("upper_bound", "theta"), of("upper_bound", h_var),
                of("lower_bound", "theta"), of("lower_bound", h_var),
                of("upper_bound", hw_var), of("lower_bound", hw_var))
        out.append((cond, tag_fit(fit, "eq1", n_bounds_excluded=int(idx.size - theta.size),
                                  **info)))
        censored.append((Condition(eq1="censored", **extra_items, gamma=g, lambda_over_d=lam),
                         tag_fit(fc, "eq1_censored", **info)))
    return out + censored


def theta_c_fit(eq1: Sequence[Pair]) -> FitResult:
    """The Γ = 0 flow-rule fit at d/λ = 1/3 (or the only Γ = 0 one); a failed result if
    there is none. Its θ1 is θc when it converged."""
    nv = [f for _, f in eq1 if f.extra.get("key") == "eq1" and same(f.extra.get("gamma"), 0.0)
          and f.extra.get("height", "measured") == "measured"]  # the scenes' h is measured
    pick = [f for f in nv if same(f.extra.get("lambda_over_d"), paper.LAMBDA_OVER_D)]
    pick = pick or nv
    if not pick:
        return not_made("eq1", f"{NA}no Γ = 0 h_stop chain in the study's grid", gamma=0.0,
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
    idx = scenes_of(sweep, regime="gravity")
    sub = sweep.sel(scene=idx)
    theta = sub["theta"].values.astype(float)
    if nv.converged:
        hnv = flow_rule_hstop(theta, nv.value("theta1_deg"), nv.value("theta2_deg"),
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
    out = [(cond, not_made("eq5", msg)), (cond, not_made("eq6_ratio", msg))]
    for tok, _ in HSTOP_EFF:
        out += [(cond.with_items(hstop_eff=tok), not_made(k, msg, hstop_eff=tok))
                for k in _EFF_KEYS]
    return out


def _froude_fits(sweep: xr.Dataset, nv: FitResult, include_unsteady: bool) -> list[Pair]:
    cond = Condition(regime="gravity")
    if applicable.is_not_applicable(nv.message):
        return _froude_failed(f"{NA}h_stop_NV needs the Γ = 0 flow rule (Eq. 1), "
                              f"{applicable.why(nv.message)}")
    short = grid_too_small("eq5", len(scenes_of(sweep, regime="gravity")),
                           "gravity-driven scene(s)")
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
    out = [(cond, with_exclusions(fits.fit_pouliquen(f["h_over_h_stop_nv"], f["froude"]),
                                  "eq5", info)),
           (cond, with_exclusions(ratio, "eq6_ratio", info))]
    for tok, _ in HSTOP_EFF:
        x = f["h_over_h_stop_eff"] if tok == "nv_x_d_over_lambda" else f["h_over_h_stop_nv"]
        surf = fits.fit_froude_surface(x, f["surface_froude"])
        res = {"eq6_surface": surf,
               "eq6_beta": fits.beta_tilde_from_surface(surf, ratio),
               "eq6_direct": fits.fit_beta_tilde(x, f["froude"])}
        out += [(cond.with_items(hstop_eff=tok),
                 with_exclusions(res[k], k, info, hstop_eff=tok)) for k in _EFF_KEYS]
    return out


# -------------------------------------------------------------------------------- Fig. 6
def _gamma_c_fit(hstop: xr.Dataset | None, nv: FitResult) -> Pair:
    cond = Condition({"theta/theta_c": paper.THETA_C_RATIO})
    lam_c = float(nv.extra.get("lambda_over_d", paper.LAMBDA_OVER_D))
    n_gammas, n_cases = applicable.largest_gamma_set(hstop, lam_c)
    need = applicable.need("gamma_c")
    if n_gammas < 2 or n_cases < need:
        return cond, not_made("gamma_c", f"{NA}at most {n_gammas} Γ value(s) and {n_cases} "
                              f"h_stop case(s) at one angle (λ/d = {lam_c:g}) in the grid; "
                              f"Fig. 6 needs at least 2 Γ and {need} cases")
    if not nv.converged or hstop is None:
        return cond, not_made("gamma_c", _theta_c_why(nv))
    theta_c = nv.value("theta1_deg")
    lam = hstop["lambda_over_d"].values.astype(float)
    kinds = _kinds(hstop)
    ok = np.isclose(lam, float(nv.extra.get("lambda_over_d", paper.LAMBDA_OVER_D)))
    theta = hstop["theta"].values.astype(float)
    angles = np.unique(theta[ok])
    if not angles.size:
        return cond, not_made("gamma_c", "no h_stop case at d/λ of the θc fit")
    best = float(angles[np.argmin(np.abs(angles / theta_c - paper.THETA_C_RATIO))])
    ratio = best / theta_c
    extra = {"theta_deg": best, "theta_over_theta_c": ratio, "theta_c_deg": theta_c}
    if abs(ratio - paper.THETA_C_RATIO) > laws.THETA_C_RATIO_TOL:
        return cond, not_made("gamma_c", f"no h_stop angle near θ/θc = {paper.THETA_C_RATIO:g}: "
                              f"nearest θ = {best:g}° gives θ/θc = {ratio:.3f} (θc = "
                              f"{theta_c:.2f}°)", **extra)
    sel = ok & np.isclose(theta, best)
    val = sel & (kinds == "value")
    cases = hstop.isel(case=np.flatnonzero(val))
    err = cases["half_width_over_d"].values.astype(float)
    if not (err.size and np.all(np.isfinite(err) & (err > 0))):
        err = None
    fit = fits.fit_gamma_c(cases["gamma"].values, cases["h_stop_over_d"].values, err)
    return cond, tag_fit(fit, "gamma_c", n_bounds_excluded=int(sel.sum() - val.sum()), **extra)


# -------------------------------------------------------------------------------- gravity
def _packing_fit(sweep: xr.Dataset, nv: FitResult, include_unsteady: bool) -> Pair:
    """Eq. 2 over the gravity scenes at the d/λ of the θc fit."""
    lam_c = float(nv.extra.get("lambda_over_d", paper.LAMBDA_OVER_D))
    idx, info = split_steady(sweep, scenes_of(sweep, regime="gravity", lambda_over_d=lam_c),
                             include_unsteady)
    cond = Condition(regime="gravity", lambda_over_d=lam_c)
    short = grid_too_small("eq2", len(idx) + info.get("n_excluded_unsteady", 0),
                           f"gravity-driven scene(s) at λ/d = {lam_c:g}")
    if short or not nv.converged:
        return cond, not_made("eq2", short or _theta_c_why(nv), **info)
    theta_c = nv.value("theta1_deg")
    fit = fits.fit_packing_fraction(values_at(sweep, "theta", idx),
                                    values_at(sweep, "phi_bulk", idx), theta_c)
    return cond, with_exclusions(fit, "eq2", info, theta_c_deg=theta_c)


def _profile_fits(sweep: xr.Dataset, i: str, include_unsteady: bool) -> list[Pair]:
    """Eq. 4 (Bagnold), the linear profile and their R² for gravity scene i."""
    m = scene_meta(sweep, i)
    cond = condition_of(m)
    if not m["steady"] and not include_unsteady:
        return [excluded_scene(k, cond, m) for k in ("eq4_bagnold", "eq4_linear", "eq4_r2")]
    z, v = profile_of(sweep, i, "vx")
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
    return [(cond, tag_fit(f, k, scene=m["scene"], better=better))
            for k, f in (("eq4_bagnold", bag), ("eq4_linear", lin), ("eq4_r2", r2))]


def gravity_fits(sweep: xr.Dataset, hstop: xr.Dataset | None, nv: FitResult,
                 include_unsteady: bool = False) -> list[Pair]:
    """The gravity-driven regime: Eq. 2, Eq. 4 per scene, Eqs. 5-6 and Γc (Fig. 6)."""
    pairs = [_packing_fit(sweep, nv, include_unsteady)]
    for i in scenes_of(sweep, regime="gravity"):
        pairs += _profile_fits(sweep, i, include_unsteady)
    pairs += _froude_fits(sweep, nv, include_unsteady)
    pairs.append(_gamma_c_fit(hstop, nv))
    return pairs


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
        pairs.append((Condition(regime="gravity"), not_made("eq2", msg)))
        pairs += _froude_failed(msg)
        pairs.append(_gamma_c_fit(hstop, nv))
        pairs += [(Condition(regime="vibration"), not_made(k, msg))
                  for k in ("phi_bulk", "xi_power", "eq9")]
    else:
        pairs += gravity_fits(sweep, hstop, nv, include_unsteady)
        pairs += vibration_fits(sweep, include_unsteady)
    for lw in laws.extra_laws():
        pairs += [(Condition.parse(c), tag_fit(f, lw.key))
                  for c, f in lw.analyse(sweep, hstop, list(pairs))]
    return pairs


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
            and scenes_of(sweep, regime="gravity")):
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
