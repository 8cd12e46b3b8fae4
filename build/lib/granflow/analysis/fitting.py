"""How every law is fitted: the outcome of a fit, the failure that says why, and the
least-squares step the fits share.

Parameter standard deviations are ``sqrt(diag(pcov))`` with the covariance scaled by the
reduced chi-square, as ``scipy.optimize.curve_fit`` does by default (``absolute_sigma=False``);
errors given as ``sigma`` therefore act as relative weights.

A fit never raises for bad data and never invents numbers: too few points, an exception in the
optimiser, a non-finite covariance, a parameter on its bound, or data the law cannot reach all
give ``converged=False``, NaN values and a ``message`` saying why. The inner optimiser failures
are raised as :class:`FitFailure` by one helper (:func:`curve_fit_checked`) and turned into the
failed result by the law's decorator (:func:`fit_of`, with the name and parameters the law
registry :mod:`granflow.analysis.laws` declares).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
from scipy.optimize import curve_fit

from granflow.analysis.laws import LAWS

BOUND_RTOL = 1e-4  # a parameter this close (relative to the bound interval) is "at the bound"


@dataclass(frozen=True)
class FitResult:
    """Outcome of one fit.

    Attributes
    ----------
    name : str
        Which law was fitted, with the paper's equation, e.g. ``"Eq. 1 flow rule"``.
    params : dict of str to float
        Fitted values (NaN when the fit failed).
    stds : dict of str to float
        One-sigma uncertainties from the (scaled) covariance, same keys as ``params``.
    converged : bool
        False when the fit failed; then every value is NaN and ``message`` says why.
    message : str
        Empty on success, otherwise the reason for the failure.
    n_points : int
        Number of finite data points actually used.
    r2 : float
        Coefficient of determination 1 - SS_res/SS_tot of the unweighted data, in the space
        where the fit is done (``extra["space"]``, "linear" or "log").
    extra : dict
        Law-specific information (imposed constants, method, covariance, dropped points ...).
    """

    name: str
    params: dict[str, float]
    stds: dict[str, float]
    converged: bool
    message: str = ""
    n_points: int = 0
    r2: float = math.nan
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def n_params(self) -> int:
        """Number of free parameters of the law (derived parameters excluded)."""
        return int(self.extra.get("n_free", len(self.params)))

    @property
    def r2_adjusted(self) -> float:
        """R^2 corrected for the number of free parameters, 1 - (1 - R^2)(n - 1)/(n - k)."""
        n, k = self.n_points, self.n_params
        if not self.converged or n - k <= 0 or not np.isfinite(self.r2):
            return math.nan
        return 1.0 - (1.0 - self.r2) * (n - 1) / (n - k)

    def value(self, parameter: str) -> float:
        """Fitted value of ``parameter``."""
        return self.params[parameter]

    def std(self, parameter: str) -> float:
        """One-sigma uncertainty of ``parameter``."""
        return self.stds[parameter]

    def as_dict(self) -> dict[str, Any]:
        """Plain-dict form (JSON-friendly apart from NaN)."""
        d = dataclasses.asdict(self)
        d["extra"] = {k: v for k, v in self.extra.items() if k != "covariance"}
        return d


def failed(name: str, parameters: Sequence[str], message: str, n_points: int = 0,
           **extra: Any) -> FitResult:
    """A non-converged :class:`FitResult` with NaN values for ``parameters``."""
    nan = {p: math.nan for p in parameters}
    return FitResult(name=name, params=dict(nan), stds=dict(nan), converged=False,
                     message=message, n_points=int(n_points), r2=math.nan, extra=dict(extra))


class FitFailure(Exception):
    """Why a fit failed, raised inside a fit function and turned into a failed
    :class:`FitResult` by the law's decorator (:func:`fit_of`)."""

    def __init__(self, message: str, n_points: int = 0, name: str | None = None,
                 **extra: Any) -> None:
        super().__init__(message)
        self.message, self.n_points, self.name, self.extra = message, int(n_points), name, extra


def never_raises(name: str, parameters: Sequence[str]) -> Callable[[Callable[..., FitResult]],
                                                                   Callable[..., FitResult]]:
    """Turn a :class:`FitFailure` into a failed FitResult named ``name`` with NaN
    ``parameters``, and any other exception of a fit function (mismatched shapes, wrong
    types...) too ("bad input: ..."), so bad data never raise."""
    def wrap(fn: Callable[..., FitResult]) -> Callable[..., FitResult]:
        @functools.wraps(fn)
        def safe(*args: Any, **kwargs: Any) -> FitResult:
            try:
                return fn(*args, **kwargs)
            except FitFailure as why:
                return failed(why.name or name, parameters, why.message, why.n_points,
                              **why.extra)
            except Exception as exc:  # noqa: BLE001
                return failed(name, parameters, f"bad input: {type(exc).__name__}: {exc}")
        return safe
    return wrap


def fit_of(key: str) -> Callable[[Callable[..., FitResult]], Callable[..., FitResult]]:
    """:func:`never_raises` with the name and parameters of the registered law ``key``."""
    law = LAWS[key]
    return never_raises(law.name, law.params)


def law_of(key: str) -> tuple[str, list[str]]:
    """(name, parameters) of the registered law ``key``."""
    return LAWS[key].name, LAWS[key].params


def as_array(x: Any) -> np.ndarray:
    """Float numpy view of an array-like or DataArray (``.values``)."""
    return np.asarray(getattr(x, "values", x), dtype=float)


def finite_points(*arrays: Any) -> tuple[np.ndarray, ...]:
    """Flatten, broadcast and keep the points where every array (None skipped) is finite."""
    present = [np.ravel(as_array(a)) for a in arrays if a is not None]
    present = list(np.broadcast_arrays(*present))
    mask = np.ones(present[0].shape, dtype=bool)
    for a in present:
        mask &= np.isfinite(a)
    out = iter([a[mask] for a in present])
    return tuple(next(out) if a is not None else None for a in arrays)


def r_squared(y: np.ndarray, yfit: np.ndarray) -> float:
    ss_res = float(np.sum((y - yfit) ** 2))
    ss_tot = float(np.sum((y - np.mean(y)) ** 2))
    return 1.0 - ss_res / ss_tot if ss_tot > 0 else math.nan


def at_bound(p: float, lo: float, hi: float) -> str:
    width = hi - lo if np.isfinite(hi - lo) else max(1.0, abs(lo if np.isfinite(lo) else hi))
    tol = BOUND_RTOL * width
    if np.isfinite(lo) and p - lo <= tol:
        return "lower"
    if np.isfinite(hi) and hi - p <= tol:
        return "upper"
    return ""


def curve_fit_checked(model: Callable[..., np.ndarray], x: np.ndarray, y: np.ndarray,
                      p0: Sequence[float], names: Sequence[str], sigma: np.ndarray | None = None,
                      bounds: tuple[Sequence[float], Sequence[float]] | None = None,
                      name: str | None = None, **extra: Any
                      ) -> tuple[np.ndarray, np.ndarray, float]:
    """Run ``curve_fit`` on the parameters ``names`` and return (popt, pcov, r2).

    Raises :class:`FitFailure` saying why it failed (carrying ``name``, when given, and
    ``extra`` for the failed result).
    """
    n, k = int(y.size), len(names)

    def fail(message: str) -> FitFailure:
        return FitFailure(message, n, name, **extra)

    if n <= k:
        raise fail(f"too few points: {n} finite point(s) for {k} parameter(s), need at "
                   f"least {k + 1}")
    kw: dict[str, Any] = {"sigma": sigma}
    if bounds is None:
        kw["maxfev"] = 2000  # Levenberg-Marquardt
    else:
        kw.update(bounds=bounds, max_nfev=2000)  # trust-region reflective
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            popt, pcov = curve_fit(model, x, y, p0=list(p0), **kw)
    except Exception as exc:  # noqa: BLE001 -- any optimiser failure is reported, not raised
        raise fail(f"optimiser failed: {type(exc).__name__}: {exc}") from None
    if not np.all(np.isfinite(popt)):
        raise fail("optimiser returned non-finite parameters")
    if not np.all(np.isfinite(pcov)) or np.any(np.diag(pcov) < 0):
        raise fail("covariance not finite (parameters not determined by the data)")
    if bounds is not None:
        lo, hi = (np.broadcast_to(np.asarray(b, float), (k,)) for b in bounds)
        for pname, p, l, h in zip(names, popt, lo, hi):
            side = at_bound(float(p), float(l), float(h))
            if side:
                raise fail(f"{pname} = {p:.6g} at its {side} bound [{l:.6g}, {h:.6g}]: the "
                           "data do not constrain the law")
    with np.errstate(all="ignore"):
        r2 = r_squared(y, model(x, *popt))
    return popt, pcov, r2


def fit_result(name: str, names: Sequence[str], popt: np.ndarray, pcov: np.ndarray, n: int,
               r2: float, derived: dict[str, tuple[float, float]] | None = None,
               **extra: Any) -> FitResult:
    """Successful FitResult from popt/pcov, plus ``derived`` {name: (value, std)}."""
    params = {p: float(v) for p, v in zip(names, popt)}
    stds = {p: float(s) for p, s in zip(names, np.sqrt(np.diag(pcov)))}
    for p, (v, s) in (derived or {}).items():
        params[p], stds[p] = float(v), float(s)
    extra.setdefault("space", "linear")
    extra["n_free"] = len(names)
    extra["covariance"] = np.asarray(pcov).tolist()
    return FitResult(name=name, params=params, stds=stds, converged=True, message="",
                     n_points=int(n), r2=float(r2), extra=extra)


def drop_bad_sigma(arrays: tuple[np.ndarray | None, ...]) -> tuple[np.ndarray | None, ...]:
    """Drop points whose error (last array) is not > 0."""
    sigma = arrays[-1]
    if sigma is None:
        return arrays
    keep = sigma > 0
    return tuple(a[keep] if a is not None else None for a in arrays)


def fit_through_origin(key: str, x: np.ndarray, y: np.ndarray, **extra: Any) -> FitResult:
    """Fit y = p x (through the origin) for the one-parameter law ``key`` of the registry."""
    name, (pname,) = law_of(key)
    if y.size and np.all(x == 0):
        return failed(name, [pname], "all abscissae are zero", y.size)
    p0 = [float(np.sum(x * y) / np.sum(x * x))] if y.size and np.sum(x * x) > 0 else [1.0]
    popt, pcov, r2 = curve_fit_checked(lambda x, p: p * x, x, y, p0, [pname])
    return fit_result(name, [pname], popt, pcov, y.size, r2, **extra)
