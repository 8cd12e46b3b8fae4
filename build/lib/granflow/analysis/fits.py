"""Fits of the paper's laws (Sections 3.1-3.3) with uncertainties from the covariance.

Every ``fit_*`` function takes numpy arrays or xarray DataArrays (their ``.values`` are used),
drops non-finite points, and returns a :class:`~granflow.analysis.fitting.FitResult`; how a fit
fails and how its uncertainties are had is :mod:`granflow.analysis.fitting`'s. Each fit
function is the fit of one law of the registry (:mod:`granflow.analysis.laws`), which declares
its name, its parameters (names unique across laws, with units) and the paper's equation, and
holds the equations themselves (``flow_rule_hstop``, ``bagnold_profile``,
``exponential_profile``, ``exponential_profile_slip``). The envelope of the transverse velocity
(Eq. 12) is fitted in :mod:`granflow.analysis.vy_envelope`.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Callable

import numpy as np
from scipy.optimize import minimize
from scipy.special import log_ndtr

from granflow.analysis.fitting import (
    FitFailure,
    FitResult,
    as_array,
    at_bound,
    curve_fit_checked,
    drop_bad_sigma,
    failed,
    finite_points,
    fit_of,
    fit_result,
    fit_through_origin,
    law_of,
    r_squared,
)
from granflow.analysis.laws import (
    LAWS,
    bagnold_profile,
    exponential_profile,
    exponential_profile_slip,
    flow_rule_hstop,
)
from granflow.core.paper_values import PHI_MAX


# --------------------------------------------------------------------------------------------
# Eq. 1: flow rule h_stop(theta)
# --------------------------------------------------------------------------------------------


def _flow_rule_p0(theta: np.ndarray, h: np.ndarray, w: np.ndarray) -> tuple[float, float, float]:
    """Grid over (θ1, θ2) with L in closed form (h is linear in L): the best starting point."""
    tmin, tmax = float(theta.min()), float(theta.max())
    th1 = np.linspace(max(0.05, tmin - 15.0), tmin - 0.02, 40)[:, None, None]
    th2 = np.linspace(tmax + 0.02, min(89.5, tmax + 25.0), 40)[None, :, None]
    t, t1, t2 = (np.tan(np.radians(a)) for a in (theta[None, None, :], th1, th2))
    g = np.log((t2 - t1) / (t - t1))  # h_stop/d for L = 1; finite since θ1 < θ < θ2
    L = np.sum(w * g * h, axis=-1) / np.sum(w * g * g, axis=-1)
    ssr = np.sum(w * (h - L[..., None] * g) ** 2, axis=-1)
    ssr = np.where(L > 0, ssr, np.inf)
    i, j = np.unravel_index(np.argmin(ssr), ssr.shape)
    if not np.isfinite(ssr[i, j]):
        return tmin - 1.0, tmax + 1.0, math.nan
    return float(th1[i, 0, 0]), float(th2[0, j, 0]), float(L[i, j])


@fit_of("eq1")
def fit_flow_rule(theta_deg: Any, h_stop_over_d: Any, h_err_over_d: Any = None) -> FitResult:
    """Fit Pouliquen's flow rule, Eq. 1, to deposit heights.

    The law is fitted in the form solved for the measured quantity,
    h_stop/d = L ln[(tan θ2 − tan θ1)/(tan θ − tan θ1)], by nonlinear least squares on h_stop
    (weighted by ``h_err_over_d`` when given), with θ1 in (0°, min θ) and θ2 in (max θ, 89°) so
    that every point lies between the divergence and the vanishing angle; a parameter ending
    on one of these bounds (data not shaped like Eq. 1) is a failure. Points with
    h_stop <= 0 (no deposit: the pile flows away) are dropped. The start is the best point of
    a (θ1, θ2) grid with L in closed form.

    Parameters
    ----------
    theta_deg : array_like
        Tilt angles θ_i (degrees).
    h_stop_over_d : array_like
        Deposit heights h_stop_i/d.
    h_err_over_d : array_like, optional
        Uncertainties of h_stop_i/d (relative weights).

    Returns
    -------
    FitResult
        ``theta1_deg``, ``theta2_deg`` (degrees) and ``L`` (in units of d).
    """
    name, names = law_of("eq1")
    theta, h, err = finite_points(theta_deg, h_stop_over_d, h_err_over_d)
    keep = h > 0
    theta, h, err = theta[keep], h[keep], (err[keep] if err is not None else None)
    theta, h, err = drop_bad_sigma((theta, h, err))
    n = h.size
    if n <= len(names):
        return failed(name, names, f"too few points: {n} finite point(s) with h_stop > 0 "
                      f"for 3 parameters, need at least 4", n)
    if np.ptp(theta) == 0:
        return failed(name, names, "all points at the same angle", n)
    w = np.ones_like(h) if err is None else 1.0 / err**2
    p0 = _flow_rule_p0(theta, h, w)
    if not math.isfinite(p0[2]) or p0[2] <= 0:
        return failed(name, names, "no flow-rule curve with L > 0 reaches the data "
                      "(h_stop must decrease with θ)", n)
    bounds = ([0.0, float(theta.max()), 0.0], [float(theta.min()), 89.0, np.inf])
    popt, pcov, r2 = curve_fit_checked(flow_rule_hstop, theta, h, p0, names, sigma=err,
                                       bounds=bounds)
    return fit_result(name, names, popt, pcov, n, r2, weighted=err is not None)


def _hessian(f: Callable[[np.ndarray], float], x: np.ndarray, step: np.ndarray) -> np.ndarray:
    """Central-difference Hessian of ``f`` at ``x``."""
    k = x.size
    hess = np.empty((k, k))
    for i in range(k):
        for j in range(i, k):
            ei, ej = np.eye(k)[i] * step[i], np.eye(k)[j] * step[j]
            v = (f(x + ei + ej) - f(x + ei - ej) - f(x - ei + ej) + f(x - ei - ej)) / (
                4 * step[i] * step[j])
            hess[i, j] = hess[j, i] = v
    return hess


def _bounds_arrays(theta: Any, h: Any, err: Any, fallback: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t, b = (np.ravel(as_array(a)) if a is not None else np.empty(0) for a in (theta, h))
    e = np.ravel(as_array(err)) if err is not None else np.full(t.shape, np.nan)
    e = np.where(np.isfinite(e) & (e > 0), e, fallback)
    keep = np.isfinite(t) & np.isfinite(b)
    return t[keep], b[keep], e[keep]


@fit_of("eq1_censored")
def fit_flow_rule_censored(theta_deg: Any, h_stop_over_d: Any, h_err_over_d: Any,
                           upper_theta_deg: Any = None, upper_h_over_d: Any = None,
                           lower_theta_deg: Any = None, lower_h_over_d: Any = None,
                           upper_err_over_d: Any = None, lower_err_over_d: Any = None
                           ) -> FitResult:
    """Eq. 1 by maximum likelihood with the h_stop bounds as censored points (Tobit).

    A value h_i ± σ_i (σ: the bracket half width) enters as a Gaussian; an upper bound
    ("the lowest probe flowed": h_stop < u_j) as log Φ((u_j − h(θ_j))/σ_j), a lower bound
    (h_stop > l_k) as log Φ((h(θ_k) − l_k)/σ_k), h(θ) Eq. 1 (infinite for θ <= θ1). A bound
    without a half width takes the median σ of the values. θ1 lies in (0°, the smallest
    angle of a value or an upper bound), θ2 above the largest angle of a value, L > 0; a
    parameter ending on its bound is a failure. Standard errors from the inverse Hessian
    of the negative log-likelihood.

    Returns
    -------
    FitResult
        ``theta1_deg``, ``theta2_deg``, ``L``; extras ``n_upper``, ``n_lower``.
    """
    name, names = law_of("eq1_censored")
    if h_err_over_d is None:
        raise FitFailure("the censored fit needs the bracket half widths (h_err_over_d) of "
                         "the values")
    theta, h, err = finite_points(theta_deg, h_stop_over_d, h_err_over_d)
    keep = (h > 0) & (err > 0)
    theta, h, err = theta[keep], h[keep], err[keep]
    n = h.size
    if n < len(names):
        raise FitFailure(f"too few points: {n} value(s) with h_stop > 0 and a half width, "
                         f"need at least {len(names)} beside the bounds", n)
    sig0 = float(np.median(err))
    tu, hu, eu = _bounds_arrays(upper_theta_deg, upper_h_over_d, upper_err_over_d, sig0)
    tl, hl, el = _bounds_arrays(lower_theta_deg, lower_h_over_d, lower_err_over_d, sig0)
    if n + tu.size + tl.size <= len(names):
        raise FitFailure(f"too few points: {n} value(s) and {tu.size + tl.size} bound(s) for "
                         f"3 parameters, need at least 4", n)
    lo = [0.0, float(theta.max()), 0.0]
    hi = [float(min(theta.min(), tu.min() if tu.size else np.inf)), 89.0,
          float(100 * max(h.max(), 1.0))]
    start = fit_flow_rule(theta, h, err)
    if start.converged:
        p0 = [start.value(p) for p in names]
    else:
        p0 = list(_flow_rule_p0(theta, h, 1.0 / err**2))
        if not math.isfinite(p0[2]) or p0[2] <= 0:
            raise FitFailure("no flow-rule curve with L > 0 reaches the values", n)
    p0 = [float(np.clip(v, a + 1e-3 * (b - a), b - 1e-3 * (b - a)))
          for v, a, b in zip(p0, lo, hi)]
    big = 1e6  # h_stop is infinite below θ1: a value or upper bound there is impossible

    def model(p: np.ndarray, t: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            m = flow_rule_hstop(t, *p)
        return np.where(np.isfinite(m), m, big)

    def nll(p: np.ndarray) -> float:
        r = (h - model(p, theta)) / err
        out = 0.5 * float(np.sum(r * r))
        if tu.size:
            out -= float(np.sum(log_ndtr((hu - model(p, tu)) / eu)))
        if tl.size:
            out -= float(np.sum(log_ndtr((model(p, tl) - hl) / el)))
        return out if math.isfinite(out) else 1e300

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        res = minimize(nll, np.array(p0), method="L-BFGS-B", bounds=list(zip(lo, hi)))
        res = minimize(nll, res.x, method="Nelder-Mead", bounds=list(zip(lo, hi)),
                       options={"xatol": 1e-8, "fatol": 1e-10, "maxiter": 20000})
    popt = np.asarray(res.x, float)
    for pname, p, a, b in zip(names, popt, lo, hi):
        side = at_bound(float(p), a, b) or ("lower" if p < a else "upper" if p > b else "")
        if side:
            raise FitFailure(f"{pname} = {p:.6g} at its {side} bound [{a:.6g}, {b:.6g}]: the "
                             "data do not constrain the law", n)
    step = np.maximum(1e-4 * np.abs(popt), 1e-5)
    try:
        pcov = np.linalg.inv(_hessian(nll, popt, step))
    except np.linalg.LinAlgError:
        raise FitFailure("the likelihood is flat (parameters not determined by the data)",
                         n) from None
    if not np.all(np.isfinite(pcov)) or np.any(np.diag(pcov) <= 0):
        raise FitFailure("covariance not finite (parameters not determined by the data)", n)
    with np.errstate(all="ignore"):
        r2 = r_squared(h, flow_rule_hstop(theta, *popt))
    return fit_result(name, names, popt, pcov, n, r2, weighted=True, n_upper=int(tu.size),
                      n_lower=int(tl.size), method="censored maximum likelihood")


# --------------------------------------------------------------------------------------------
# Eq. 2: packing fraction against tilt
# --------------------------------------------------------------------------------------------


@fit_of("eq2")
def fit_packing_fraction(theta_deg: Any, phi: Any, theta_c_deg: float) -> FitResult:
    """Fit c3D of Eq. 2, φ(θ) = φ_max − c3D (θ − θc), with φ_max imposed.

    Linear least squares of (φ_max − φ) against (θ − θc) through the origin, with the
    paper's φ_max = 0.595 (:data:`granflow.core.paper_values.PHI_MAX`).

    Parameters
    ----------
    theta_deg : array_like
        Tilt angles (degrees).
    phi : array_like
        Bulk packing fractions.
    theta_c_deg : float
        Critical angle θc (degrees), θ1 of the vibration-free flow rule.

    Returns
    -------
    FitResult
        ``c3D`` in units of 1/degree.
    """
    theta, p = finite_points(theta_deg, phi)
    return fit_through_origin("eq2", theta - theta_c_deg, PHI_MAX - p, phi_max=PHI_MAX,
                              theta_c_deg=theta_c_deg)


# --------------------------------------------------------------------------------------------
# Eq. 4: Bagnold and linear velocity profiles
# --------------------------------------------------------------------------------------------


@fit_of("eq4_bagnold")
def fit_bagnold(z: Any, v: Any, h: float) -> FitResult:
    """Fit the amplitude of the Bagnold profile, Eq. 4, with the free-surface height imposed.

    v(z) = a [h^{3/2} − (h − z)^{3/2}] is linear in a; ``h`` is the measured free-surface
    height (not fitted). Use any consistent units, e.g. z/d and v/sqrt(gd); then a has units
    of v/z^{3/2}.

    Parameters
    ----------
    z : array_like
        Heights above the bed.
    v : array_like
        Mean flow velocity at z.
    h : float
        Free-surface height, same unit as z.

    Returns
    -------
    FitResult
        ``a_bagnold``.
    """
    if not (np.isfinite(h) and h > 0):
        raise FitFailure(f"free-surface height h = {h!r} must be > 0")
    zz, vv = finite_points(z, v)
    return fit_through_origin("eq4_bagnold", bagnold_profile(zz, 1.0, h), vv, h=float(h))


@fit_of("eq4_linear")
def fit_linear_profile(z: Any, v: Any) -> FitResult:
    """Fit a linear velocity profile v = b z + v0, the thin-pile alternative to Eq. 4.

    A slip velocity v0 at z = 0 is fitted as well, because DEM profiles above a rough bed of
    fixed beads need not vanish exactly at the chosen z origin; compare with
    :func:`better_profile`, which accounts for the extra parameter.

    Parameters
    ----------
    z, v : array_like
        Heights and velocities.

    Returns
    -------
    FitResult
        ``b_linear`` and ``v0_linear``.
    """
    name, names = law_of("eq4_linear")
    zz, vv = finite_points(z, v)
    if zz.size and np.ptp(zz) == 0:
        raise FitFailure("all points at the same height", zz.size)
    popt, pcov, r2 = curve_fit_checked(lambda z, b, v0: b * z + v0, zz, vv, [1.0, 0.0], names)
    return fit_result(name, names, popt, pcov, zz.size, r2, offset=True)


def better_profile(bagnold: FitResult, linear: FitResult) -> str:
    """Which of a Bagnold (Eq. 4) and a linear fit describes the profile better.

    Compares adjusted R^2 (so a two-parameter linear fit is not favoured for its extra
    parameter). Returns ``"bagnold"``, ``"linear"``, or ``"none"`` if both fits failed; a
    failed fit loses against a converged one.
    """
    rb, rl = bagnold.r2_adjusted, linear.r2_adjusted
    if not np.isfinite(rb) and not np.isfinite(rl):
        return "none"
    if not np.isfinite(rl):
        return "bagnold"
    if not np.isfinite(rb):
        return "linear"
    return "bagnold" if rb >= rl else "linear"


# --------------------------------------------------------------------------------------------
# Eqs. 5 and 6: Froude-number scalings
# --------------------------------------------------------------------------------------------


@fit_of("eq5")
def fit_pouliquen(h_over_h_stop: Any, froude: Any) -> FitResult:
    """Fit Pouliquen's scaling, Eq. 5, Fr = v/sqrt(gh) = β h/h_stop (through the origin).

    Returns
    -------
    FitResult
        ``beta_pouliquen``.
    """
    x, y = finite_points(h_over_h_stop, froude)
    return fit_through_origin("eq5", x, y)


@fit_of("eq6_surface")
def fit_froude_surface(h_over_h_stop_eff: Any, surface_froude: Any) -> FitResult:
    """Fit the surface form of Eq. 6, v_s/sqrt(gh) = c (h/h_stop^eff − 1) (Fig. 7).

    One-parameter least squares through (h/h_stop^eff, Fr_s) = (1, 0).

    Returns
    -------
    FitResult
        ``c_surface``.
    """
    x, y = finite_points(h_over_h_stop_eff, surface_froude)
    return fit_through_origin("eq6_surface", x - 1.0, y)


@fit_of("eq6_direct")
def fit_beta_tilde(h_over_h_stop_eff: Any, froude: Any) -> FitResult:
    """Direct fit of Eq. 6, Fr = v/sqrt(gh) = β̃ (h/h_stop^eff − 1), on the mean velocity.

    Returns
    -------
    FitResult
        ``beta_tilde_direct``.
    """
    x, y = finite_points(h_over_h_stop_eff, froude)
    return fit_through_origin("eq6_direct", x - 1.0, y)


@fit_of("eq6_ratio")
def fit_velocity_ratio(v_mean: Any, v_surface: Any) -> FitResult:
    """Mean ratio <v/v_s> of depth-averaged to surface velocity (Fig. 7 inset).

    The value is the arithmetic mean of the per-run ratios; its std is the standard error of
    that mean (sample std / sqrt(n)); the sample std itself is in ``extra["spread"]``.

    Returns
    -------
    FitResult
        ``v_over_vs``.
    """
    name = LAWS["eq6_ratio"].name
    v, vs = finite_points(v_mean, v_surface)
    keep = vs != 0
    r = v[keep] / vs[keep]
    n = r.size
    if n < 2:
        return failed(name, ["v_over_vs"], f"too few points: {n} finite ratio(s), need at "
                      "least 2 for an uncertainty", n)
    spread = float(np.std(r, ddof=1))
    return FitResult(name=name, params={"v_over_vs": float(np.mean(r))},
                     stds={"v_over_vs": spread / math.sqrt(n)}, converged=True, n_points=n,
                     extra={"spread": spread, "space": "linear", "n_free": 1})


@fit_of("eq6_beta")
def beta_tilde_from_surface(surface: FitResult, ratio: FitResult) -> FitResult:
    """β̃ = c × <v/v_s>, as the paper obtains β̃_simu (Section 3.2.2).

    The std propagates both (independent) uncertainties:
    σ² = (<v/v_s> σ_c)² + (c σ_ratio)².

    Parameters
    ----------
    surface : FitResult
        From :func:`fit_froude_surface`.
    ratio : FitResult
        From :func:`fit_velocity_ratio`.

    Returns
    -------
    FitResult
        ``beta_tilde``.
    """
    name = LAWS["eq6_beta"].name
    n = min(surface.n_points, ratio.n_points)
    if not surface.converged or not ratio.converged:
        why = "; ".join(f"{f.name}: {f.message}" for f in (surface, ratio) if not f.converged)
        return failed(name, ["beta_tilde"], f"input fit failed ({why})", n)
    c, sc = surface.value("c_surface"), surface.std("c_surface")
    r, sr = ratio.value("v_over_vs"), ratio.std("v_over_vs")
    return FitResult(name=name, params={"beta_tilde": c * r},
                     stds={"beta_tilde": math.hypot(r * sc, c * sr)}, converged=True,
                     n_points=n, r2=surface.r2,
                     extra={"c_surface": c, "v_over_vs": r, "space": "linear", "n_free": 1,
                            "n_points_surface": surface.n_points,
                            "n_points_ratio": ratio.n_points})


# --------------------------------------------------------------------------------------------
# Fig. 6: critical relative acceleration Gamma_c
# --------------------------------------------------------------------------------------------


@fit_of("gamma_c")
def fit_gamma_c(gamma: Any, h_stop_over_d: Any, h_err_over_d: Any = None) -> FitResult:
    """Critical relative acceleration Γc where h_stop vanishes at fixed θ/θc (Fig. 6).

    Fits h_stop = h0 (1 − Γ/Γc) as the straight line h_stop = h0 − s Γ (weighted by
    ``h_err_over_d`` when given) and reports Γc = h0/s with the delta-method std
    σ²(Γc) = Γc² [σ²(h0)/h0² + σ²(s)/s² − 2 cov(h0, s)/(h0 s)]. Points with h_stop <= 0 (the
    deposit has already vanished) are dropped, since the straight line holds only up to Γc.
    Select the points at θ/θc = 1.05 before calling.

    Parameters
    ----------
    gamma : array_like
        Relative accelerations Γ_i.
    h_stop_over_d : array_like
        Deposit heights h_stop_i/d at the same θ.
    h_err_over_d : array_like, optional
        Their uncertainties (relative weights).

    Returns
    -------
    FitResult
        ``h0_over_d`` (h_stop/d at Γ = 0) and ``Gamma_c``; the slope in ``extra["slope"]``.
    """
    name, names = law_of("gamma_c")
    g, h, err = finite_points(gamma, h_stop_over_d, h_err_over_d)
    keep = h > 0
    g, h, err = drop_bad_sigma((g[keep], h[keep], err[keep] if err is not None else None))
    if g.size and np.ptp(g) == 0:
        return failed(name, names, "all points at the same Γ", g.size)
    (h0, s), pcov, r2 = curve_fit_checked(lambda x, h0, s: h0 - s * x, g, h,
                                          [float(np.mean(h)) if h.size else 1.0, 0.0],
                                          ["h0_over_d", "slope"], sigma=err)
    if not (h0 > 0 and s > 0):
        return failed(name, names, f"h_stop does not decrease towards zero with Γ (h0 = "
                      f"{h0:.4g}, slope = {-s:.4g}): Γc is unreachable", g.size)
    gc = h0 / s
    rel2 = pcov[0, 0] / h0**2 + pcov[1, 1] / s**2 - 2 * pcov[0, 1] / (h0 * s)
    res = fit_result(name, ["h0_over_d"], [h0], pcov[:1, :1], g.size, r2,
                     derived={"Gamma_c": (gc, gc * math.sqrt(max(rel2, 0.0)))},
                     slope=float(-s), slope_std=float(math.sqrt(pcov[1, 1])))
    res.extra.update(n_free=2, covariance_h0_slope=np.asarray(pcov).tolist())
    return res


# --------------------------------------------------------------------------------------------
# Eq. 7: exponential velocity profile
# --------------------------------------------------------------------------------------------


@fit_of("eq7")
def fit_exponential_profile(z_over_d: Any, v_over_sqrt_gd: Any, H_over_d: float) -> FitResult:
    """Fit the exponential profile, Eq. 7, with the pile height H imposed.

    Nonlinear least squares in z/d and v/sqrt(gd), with ξ/d in (1e-3, 100 H/d): a fit that
    runs to the upper bound means the profile is linear (not exponential), one at the lower
    bound a step; both are reported as failures. The start is the best ξ of a logarithmic
    grid with v_s in closed form.

    Parameters
    ----------
    z_over_d : array_like
        Heights above the bed, z/d.
    v_over_sqrt_gd : array_like
        Velocities v/sqrt(gd).
    H_over_d : float
        Pile height H/d (v_s = v(H)).

    Returns
    -------
    FitResult
        ``vs_over_sqrt_gd`` and ``xi_over_d``.
    """
    name, names = law_of("eq7")
    if not (np.isfinite(H_over_d) and H_over_d > 0):
        return failed(name, names, f"pile height H/d = {H_over_d!r} must be > 0")
    z, v = finite_points(z_over_d, v_over_sqrt_gd)
    if z.size <= 2:
        return failed(name, names, f"too few points: {z.size} finite point(s) for 2 "
                      "parameters, need at least 3", z.size)
    lo, hi = 1e-3, 100.0 * H_over_d
    w = np.ones_like(v)
    best = (math.inf, 1.0, H_over_d / 3)
    for xi in np.geomspace(lo * 10, hi / 10, 80):
        g = exponential_profile(z, 1.0, xi, H_over_d)
        vs = float(np.sum(w * g * v) / np.sum(w * g * g))
        ssr = float(np.sum(w * (v - vs * g) ** 2))
        if ssr < best[0]:
            best = (ssr, vs, float(xi))

    def model(z, vs, xi):
        return exponential_profile(z, vs, xi, H_over_d)

    popt, pcov, r2 = curve_fit_checked(model, z, v, best[1:], names,
                                       bounds=([-np.inf, lo], [np.inf, hi]))
    return fit_result(name, names, popt, pcov, z.size, r2, H_over_d=float(H_over_d))


@fit_of("eq7_slip")
def fit_exponential_profile_slip(z_over_d: Any, v_over_sqrt_gd: Any, H_over_d: float
                                 ) -> FitResult:
    """Fit Eq. 7 with a slip velocity at the bed (:func:`exponential_profile_slip`).

    The paper's Eq. 7 forces v(0) = 0; beads rolling over the tops of the bed spheres need
    not. Same bounds and start as :func:`fit_exponential_profile` (the no-slip ξ), v0 free.

    Returns
    -------
    FitResult
        ``v0_slip_over_sqrt_gd``, ``vs_slip_over_sqrt_gd``, ``xi_slip_over_d``.
    """
    name, names = law_of("eq7_slip")
    if not (np.isfinite(H_over_d) and H_over_d > 0):
        return failed(name, names, f"pile height H/d = {H_over_d!r} must be > 0")
    z, v = finite_points(z_over_d, v_over_sqrt_gd)
    if z.size <= 3:
        return failed(name, names, f"too few points: {z.size} finite point(s) for 3 "
                      "parameters, need at least 4", z.size)
    lo, hi = 1e-3, 100.0 * H_over_d
    w = np.ones_like(v)
    best = (math.inf, 0.0, 1.0, H_over_d / 3)
    for xi in np.geomspace(lo * 10, hi / 10, 80):
        g = -np.expm1(-z / xi) / -np.expm1(-H_over_d / xi)
        A = np.stack([1.0 - g, g], axis=1) * np.sqrt(w)[:, None]
        coef, *_ = np.linalg.lstsq(A, v * np.sqrt(w), rcond=None)
        ssr = float(np.sum((A @ coef - v * np.sqrt(w)) ** 2))
        if ssr < best[0]:
            best = (ssr, float(coef[0]), float(coef[1]), float(xi))

    def model(z, v0, vs, xi):
        return exponential_profile_slip(z, v0, vs, xi, H_over_d)

    popt, pcov, r2 = curve_fit_checked(model, z, v, best[1:], names,
                                       bounds=([-np.inf, -np.inf, lo], [np.inf, np.inf, hi]))
    return fit_result(name, names, popt, pcov, z.size, r2, H_over_d=float(H_over_d))


# --------------------------------------------------------------------------------------------
# Eq. 9: shear rate against granular temperature
# --------------------------------------------------------------------------------------------


@fit_of("eq9")
def fit_shear_rate_temperature(T_over_gd: Any, shear_rate: Any) -> FitResult:
    """Fit Eq. 9, γ̇ sqrt(d/g) = α (T/(gd))^β, over many (z, run) points (Fig. 11).

    Only points with both values > 0 are used (``extra["n_dropped"]`` counts the others).
    Linear least squares of ln γ̇ on ln T, which weighs the several decades of Fig. 11
    evenly; α = exp(intercept) with σ_α = α σ_intercept, and R² is in log space.

    Parameters
    ----------
    T_over_gd : array_like
        Granular temperatures T/(gd).
    shear_rate : array_like
        Shear rates γ̇ sqrt(d/g).

    Returns
    -------
    FitResult
        ``alpha`` and ``beta``.
    """
    name, _ = law_of("eq9")
    t, s = finite_points(T_over_gd, shear_rate)
    keep = (t > 0) & (s > 0)
    n_dropped = int(t.size - keep.sum())
    t, s = t[keep], s[keep]
    if t.size and np.ptp(t) == 0:
        raise FitFailure("all points at the same temperature", t.size)
    (lna, beta), pcov, r2 = curve_fit_checked(lambda x, c, b: c + b * x, np.log(t), np.log(s),
                                              [0.0, 1.0], ["ln_alpha", "beta"], n_dropped=n_dropped)
    alpha = math.exp(lna)
    res = fit_result(name, [], [], np.zeros((0, 0)), t.size, r2,
                     derived={"alpha": (alpha, alpha * math.sqrt(pcov[0, 0])),
                              "beta": (beta, math.sqrt(pcov[1, 1]))},
                     space="log", method="loglog", n_dropped=n_dropped)
    res.extra.update(n_free=2, covariance_ln_alpha_beta=np.asarray(pcov).tolist())
    return res


# --------------------------------------------------------------------------------------------
# Eq. 10: temperature decay length
# --------------------------------------------------------------------------------------------


@fit_of("eq10")
def fit_temperature_decay(z_over_d: Any, T: Any) -> FitResult:
    """Fit Eq. 10, T(z)/T_max = A exp(−z/ℓ) with ℓ = βξ, away from the boundaries (Fig. 12).

    T is normalised by its largest finite value over the points given (the caller picks
    them away from the bed and the free surface); the fit is linear least squares of
    ln(T/T_max) = ln A − z/ℓ (in log space, since T decays over decades), on T > 0.
    With z in units of d, ℓ is ℓ/d; ξ/d = ℓ/(βd) for the β of Eq. 9.

    Parameters
    ----------
    z_over_d : array_like
        Heights z/d.
    T : array_like
        Granular temperature (any unit; it is normalised).

    Returns
    -------
    FitResult
        ``T0_over_Tmax`` (the prefactor A) and ``ell_over_d``.
    """
    name, names = law_of("eq10")
    z, t = finite_points(z_over_d, T)
    if not t.size or not np.any(t > 0):
        return failed(name, names, "no finite positive temperature", 0)
    t = t / t.max()
    keep = t > 0
    z, t = z[keep], t[keep]
    if z.size and np.ptp(z) == 0:
        return failed(name, names, "all points at the same height", z.size)
    (lna, m), pcov, r2 = curve_fit_checked(lambda x, c, m: c + m * x, z, np.log(t), [0.0, -0.1],
                                           ["ln_A", "slope"])
    if not m < 0:
        return failed(name, names, f"temperature does not decay with z in the window "
                      f"(slope of ln T = {m:.4g})", z.size)
    A, ell = math.exp(lna), -1.0 / m
    res = fit_result(name, [], [], np.zeros((0, 0)), z.size, r2,
                     derived={"T0_over_Tmax": (A, A * math.sqrt(pcov[0, 0])),
                              "ell_over_d": (ell, ell**2 * math.sqrt(pcov[1, 1]))},
                     space="log")
    res.extra.update(n_free=2, covariance_ln_A_slope=np.asarray(pcov).tolist())
    return res


# --------------------------------------------------------------------------------------------
# Fig. 10: xi/d against Gamma
# --------------------------------------------------------------------------------------------


@fit_of("xi_power")
def fit_xi_power_law(gamma: Any, xi_over_d: Any, xi_err: Any = None) -> FitResult:
    """Fit ξ/d = a Γ^p across runs (Fig. 10; the paper finds ξ/d ∝ 1/Γ, p ≈ −1).

    Linear least squares of ln(ξ/d) on ln Γ; ``xi_err`` (absolute errors of ξ/d) weight the
    points as σ_ln = err/ξ. Only Γ > 0 and ξ > 0 are used. σ_a = a σ(ln a); R² is in log space.

    Parameters
    ----------
    gamma : array_like
        Relative accelerations Γ.
    xi_over_d : array_like
        ξ/d (or δ/(βd)) from the profile fits.
    xi_err : array_like, optional
        Their uncertainties.

    Returns
    -------
    FitResult
        ``xi_prefactor`` (a) and ``xi_exponent`` (p).
    """
    name, names = law_of("xi_power")
    g, xi, err = finite_points(gamma, xi_over_d, xi_err)
    keep = (g > 0) & (xi > 0)
    g, xi, err = drop_bad_sigma((g[keep], xi[keep], err[keep] if err is not None else None))
    if g.size and np.ptp(g) == 0:
        return failed(name, names, "all points at the same Γ", g.size)
    sig = None if err is None else err / xi
    (lna, p), pcov, r2 = curve_fit_checked(lambda x, c, p: c + p * x, np.log(g), np.log(xi),
                                           [0.0, -1.0], ["ln_a", "xi_exponent"], sigma=sig)
    a = math.exp(lna)
    res = fit_result(name, [], [], np.zeros((0, 0)), g.size, r2,
                     derived={"xi_prefactor": (a, a * math.sqrt(pcov[0, 0])),
                              "xi_exponent": (p, math.sqrt(pcov[1, 1]))}, space="log")
    res.extra.update(n_free=2, covariance_ln_a_p=np.asarray(pcov).tolist())
    return res
