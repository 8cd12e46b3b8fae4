"""Eq. 12: the amplitude envelope of the transverse velocity v_y(z) and its exponential
fit, on the whole envelope or where it stands clear of its noise floor (Fig. 13b).

The fits return :class:`~granflow.analysis.fitting.FitResult` and fail as every fit does
(:mod:`granflow.analysis.fitting`); the clearance factor is the registry's
(:data:`granflow.analysis.laws.VY_CLEAR_FACTOR`).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
from scipy.optimize import curve_fit

from granflow.analysis.fitting import (
    FitResult,
    as_array,
    curve_fit_checked,
    failed,
    finite_points,
    fit_of,
    fit_result,
    law_of,
    never_raises,
    r_squared,
)
from granflow.analysis.laws import VY_CLEAR_FACTOR


def vy_envelope(vy: Any, method: str = "rms", phase_dim: str = "phase") -> Any:
    """Amplitude envelope of a phase-resolved transverse velocity v_y(phase, z) (Fig. 13b).

    ``method="rms"`` (default): sqrt(2 <v_y²>_phase), the exact amplitude f(z) of Eq. 11
    for a sinusoid sampled at equally spaced phases (even only 4 per period, as the paper's
    T/4 output), and less noisy than a maximum. ``method="max"``: max |v_y| over phases, what
    a superposition plot shows; it underestimates f(z) for coarse phase sampling. Noise of
    variance σ² biases both upwards where f(z) is small: rms gives sqrt(f² + 2σ²), max the
    largest of the noisy samples (worse with more phases), which flattens the tail and
    lowers κ; restrict the fit with ``z_window`` to where the envelope is above the noise.

    Parameters
    ----------
    vy : xarray.DataArray or array_like
        DataArray with a ``phase_dim`` dimension, or numpy array with phases along axis 0.
    method : {"rms", "max"}
    phase_dim : str
        Name of the phase dimension of a DataArray.

    Returns
    -------
    xarray.DataArray or numpy.ndarray
        Envelope without the phase dimension (same type as the input).
    """
    if method not in ("rms", "max"):
        raise ValueError(f"method = {method!r} is not one of 'rms', 'max'")
    if hasattr(vy, "dims"):
        if method == "rms":
            return np.sqrt(2.0 * (vy**2).mean(phase_dim, skipna=True))
        return abs(vy).max(phase_dim, skipna=True)
    a = as_array(vy)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        if method == "rms":
            return np.sqrt(2.0 * np.nanmean(a**2, axis=0))
        return np.nanmax(np.abs(a), axis=0)


def _envelope_points(vy: Any, z_over_d: Any, method: str, phase_dim: str = "phase",
                     z_dim: str = "z") -> tuple[np.ndarray, np.ndarray] | str:
    """(z/d, envelope of :func:`vy_envelope`) flattened, or why they cannot be had."""
    if method not in ("rms", "max"):
        return f"method = {method!r} is not one of 'rms', 'max'"
    if z_over_d is None:
        if not hasattr(vy, "coords") or z_dim not in vy.coords:
            return f"z_over_d not given and vy has no {z_dim!r} coordinate"
        z_over_d = vy[z_dim]
    try:
        env = np.ravel(as_array(vy_envelope(vy, method=method, phase_dim=phase_dim)))
    except Exception as exc:  # noqa: BLE001 -- wrong dims are reported, not raised
        return f"cannot take the envelope: {type(exc).__name__}: {exc}"
    z = np.ravel(as_array(z_over_d))
    if z.shape != env.shape:
        return f"z has {z.size} values but the envelope {env.size}"
    return z, env


def _window(z: np.ndarray, z_window: tuple[float | None, float | None] | None) -> np.ndarray:
    if z_window is None:
        return np.ones(z.shape, dtype=bool)
    lo, hi = z_window
    lo = -np.inf if lo is None else lo
    hi = np.inf if hi is None else hi
    return (z >= lo) & (z <= hi)


@fit_of("eq12")
def fit_vy_envelope(vy: Any, z_over_d: Any = None, method: str = "rms",
                    z_window: tuple[float | None, float | None] | None = None,
                    phase_dim: str = "phase", z_dim: str = "z") -> FitResult:
    """Fit the exponential envelope of Eq. 12, v_y(z)/sqrt(gd) = γ exp(−κ z/d).

    The envelope is taken with :func:`vy_envelope` (``method``), then γ and κ are fitted by
    nonlinear least squares on the envelope itself (linear space: the noise floor high in the
    pile does not dominate, as it would in log space), started from a log-linear fit.
    δ/d = 1/κ is the penetration depth, σ(δ/d) = σ_κ/κ².

    Parameters
    ----------
    vy : xarray.DataArray or array_like
        v_y/sqrt(gd) with dims (phase, z); numpy arrays have phases along axis 0.
    z_over_d : array_like, optional
        Heights z/d; defaults to the ``z_dim`` coordinate of a DataArray (required for numpy).
    method : {"rms", "max"}
        Envelope definition, see :func:`vy_envelope`.
    z_window : (float or None, float or None), optional
        Range of z/d fitted.

    Returns
    -------
    FitResult
        ``gamma_vy``, ``kappa`` and ``delta_over_d``.
    """
    name, names = f"Eq. 12 v_y envelope ({method})", ["gamma_vy", "kappa", "delta_over_d"]
    points = _envelope_points(vy, z_over_d, method, phase_dim, z_dim)
    if isinstance(points, str):
        return failed(name, names, points)
    z, e = finite_points(*points)
    keep = _window(z, z_window)
    z, e = z[keep], e[keep]
    pos = e > 0
    if pos.sum() >= 2 and np.ptp(z[pos]) > 0:
        m, c = np.polyfit(z[pos], np.log(e[pos]), 1)
        p0 = [math.exp(c), max(-m, 1e-3)]
    else:
        p0 = [float(np.max(e)) if e.size else 1.0, 0.1]
    (g, k), pcov, r2 = curve_fit_checked(lambda x, g, k: g * np.exp(-k * x), z, e, p0,
                                         ["gamma_vy", "kappa"], name=name)
    if not k > 0:
        return failed(name, names, f"envelope does not decay with z (kappa = {k:.4g})", z.size)
    return fit_result(name, ["gamma_vy", "kappa"], [g, k], pcov, z.size, r2,
                      derived={"delta_over_d": (1.0 / k, math.sqrt(pcov[1, 1]) / k**2)},
                      method=method, z_window=z_window)


@never_raises("Eq. 12 v_y envelope noise floor", ["gamma_vy_floor_fit", "kappa_floor_fit",
                                                     "vy_floor"])
def fit_vy_noise_floor(z_over_d: Any, envelope: Any) -> FitResult:
    """Noise floor of a v_y envelope: env(z) = sqrt(γ² e^{−2κz} + floor²).

    The phase means of v_y carry noise of their own, so the envelope of a decaying wave
    levels off at a floor high in the pile; this three-parameter fit (linear space, all
    points) measures that floor. A floor at zero (no noise resolved) is a converged fit with
    ``vy_floor = 0``.

    Returns
    -------
    FitResult
        ``gamma_vy_floor_fit``, ``kappa_floor_fit``, ``vy_floor`` (same unit as envelope).
    """
    name, names = "Eq. 12 v_y envelope noise floor", ["gamma_vy_floor_fit",
                                                       "kappa_floor_fit", "vy_floor"]
    z, e = finite_points(z_over_d, envelope)
    pos = e > 0
    if pos.sum() < 4 or np.ptp(z[pos]) == 0:
        return failed(name, names, f"too few points: {int(pos.sum())} positive envelope "
                      "value(s), need at least 4", int(pos.sum()))
    m, c = np.polyfit(z[pos], np.log(e[pos]), 1)
    floor0 = float(np.min(e[pos]))

    def model(x, g, k, f):
        return np.sqrt((g * np.exp(-k * x)) ** 2 + f ** 2)

    kw = dict(p0=[math.exp(c), max(-m, 1e-3), 0.5 * floor0],
              bounds=([0.0, 0.0, 0.0], [np.inf, np.inf, np.inf]))
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            popt, pcov = curve_fit(model, z, e, max_nfev=4000, **kw)
    except Exception as exc:  # noqa: BLE001
        return failed(name, names, f"optimiser failed: {type(exc).__name__}: {exc}", z.size)
    popt = np.abs(popt)
    stds = np.sqrt(np.abs(np.diag(pcov))) if np.all(np.isfinite(pcov)) else np.full(3, np.nan)
    with np.errstate(all="ignore"):
        r2 = r_squared(e, model(z, *popt))
    return FitResult(name=name, params=dict(zip(names, map(float, popt))),
                     stds=dict(zip(names, map(float, stds))), converged=True, n_points=z.size,
                     r2=r2, extra={"space": "linear", "n_free": 3})


def clear_of_floor(z_over_d: Any, envelope: Any, floor: float,
                   factor: float = VY_CLEAR_FACTOR) -> np.ndarray:
    """Mask of the points from the bottom up to the first one whose envelope falls below
    ``factor`` × ``floor`` (the envelope "stands clear of its noise floor" there)."""
    z, e = as_array(z_over_d).ravel(), as_array(envelope).ravel()
    order = np.argsort(z)
    keep = np.zeros(z.shape, bool)
    for i in order:
        if not (np.isfinite(e[i]) and e[i] > factor * floor):
            break
        keep[i] = True
    return keep


@fit_of("eq12")
def fit_vy_envelope_clear(vy: Any, z_over_d: Any = None) -> FitResult:
    """Eq. 12 only where the envelope stands clear of its noise floor.

    The rms envelope (:func:`vy_envelope`) levels off at the noise of the phase means,
    env = sqrt(f(z)² + floor²); the floor comes from :func:`fit_vy_noise_floor` on the whole
    envelope. Eq. 12, γ exp(−κ z/d), is then fitted (linear space, as
    :func:`fit_vy_envelope`) to sqrt(env² − floor²) on the points from the bed up to the
    first one below :data:`VY_CLEAR_FACTOR` × floor. Without a resolved floor every point is used.
    ``extra``: ``vy_floor``, ``z_window`` (the z/d range fitted), ``clear_factor``,
    ``n_below_floor``.

    Parameters
    ----------
    vy : xarray.DataArray or array_like
        v_y/sqrt(gd) with dims (phase, z); numpy arrays have phases along axis 0.
    z_over_d : array_like, optional
        Heights z/d (default: the DataArray's ``z`` coordinate).

    Returns
    -------
    FitResult
        ``gamma_vy``, ``kappa`` and ``delta_over_d``.
    """
    method, factor = "rms", VY_CLEAR_FACTOR
    name, names = law_of("eq12")
    points = _envelope_points(vy, z_over_d, method)
    if isinstance(points, str):
        return failed(name, names, points)
    z, env = finite_points(*points)
    nf = fit_vy_noise_floor(z, env)
    floor = nf.value("vy_floor") if nf.converged else 0.0
    keep = clear_of_floor(z, env, floor, factor) if floor > 0 else np.ones(z.shape, bool)
    info = {"vy_floor": float(floor), "clear_factor": float(factor),
            "n_below_floor": int(z.size - keep.sum()), "method": method}
    if keep.sum() < 3:
        return failed(name, names, f"the envelope stands clear of {factor:g} x its noise "
                      f"floor ({floor:.3g}) at {int(keep.sum())} point(s), need at least 3",
                      int(keep.sum()), **info)
    zk = z[keep]
    ek = np.sqrt(np.clip(env[keep] ** 2 - floor ** 2, 0.0, None))
    info["z_window"] = [float(zk.min()), float(zk.max())]
    pos = ek > 0
    if pos.sum() >= 2 and np.ptp(zk[pos]) > 0:
        m, c = np.polyfit(zk[pos], np.log(ek[pos]), 1)
        p0 = [math.exp(c), max(-m, 1e-3)]
    else:
        p0 = [float(np.max(ek)), 0.1]
    (g, k), pcov, r2 = curve_fit_checked(lambda x, g, k: g * np.exp(-k * x), zk, ek, p0,
                                         ["gamma_vy", "kappa"], name=name, **info)
    if not k > 0:
        return failed(name, names, f"envelope does not decay with z (kappa = {k:.4g})",
                      zk.size, **info)
    return fit_result(name, ["gamma_vy", "kappa"], [g, k], pcov, zk.size, r2,
                      derived={"delta_over_d": (1.0 / k, math.sqrt(pcov[1, 1]) / k**2)}, **info)
