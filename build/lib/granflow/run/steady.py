"""Steady-state test of a chute-flow run (paper Section 2.2).

The paper calls a flow steady after checking "(i) the stationarity of the surface velocity in
time and (ii) the uniformity of the velocity profile". This module makes both checks precise
on the run's time series (an ``xarray.Dataset`` with dimension ``time`` in seconds and the
variables ``surface_vx``, ``mean_vx``, ``kinetic_energy``, ``free_surface`` and
``vx_slab(time, slab)``), and decides whether a run should go on, be averaged, or stop at its
time limit.

Criteria (all velocities in m/s; ``w`` is ``window``; windows are aligned to the last sample
``t_end``: the last window is ``(t_end - w, t_end]``, the previous one ``(t_end - 2w, t_end - w]``)

(i) stationarity
    ``m1``, ``m2`` are the means of ``surface_vx`` over the previous and the last window. The
    statistical error of ``m2 - m1`` comes from batch means: the two windows are detrended
    together by one straight line (so a drift does not count as noise), each window is cut into
    ``n_batches`` batches, and ``se = s_b sqrt(2 / n_batches)`` with ``s_b`` the standard
    deviation of the ``2 n_batches`` batch means of the residuals. Stationary iff::

        |m2 - m1| <= max(drift_tolerance * |m2|, n_sigma * se)

(ii) uniformity
    ``u_k`` is the mean of ``vx_slab`` in x-slab ``k`` over the last window, ``u`` their
    average. Uniform iff::

        max_k |u_k - u| <= max(uniformity_tolerance * |u|, v_floor)

arrest
    A pile is arrested when the last-window means of ``surface_vx``, ``mean_vx`` and every
    ``u_k`` are below ``v_floor`` in magnitude and neither ``|surface_vx|`` nor ``|mean_vx|``
    grows: ``|m2| - |m1| <= max(drift_tolerance * |m2|, n_sigma * se)``. An arrested pile is
    reported as steady with ``flowing = False``; ``flowing`` and ``steady`` are separate flags.

Too little data (less than two windows, or fewer than ``min_samples`` samples in one of them)
gives ``steady = False`` with reason ``"too short"``. Non-finite samples (e.g. ``surface_vx``
of a snapshot with no surface beads) are skipped; a window left with too few finite samples,
or an x-slab with none, gives reason ``"non-finite values in the last two windows"``.

Decision (:func:`next_action`, what the production :class:`SteadyController` runs after every
segment): average once steady and past ``steady.min_flow_time``; give up once the next
segment would pass ``timing.max_time`` (:func:`granflow.run.simulate.give_up_reason` words
the verdict); continue otherwise. The tolerances are the config's ``steady`` section
(:class:`SteadyCriteria`; their defaults live in the config schema).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Mapping

import numpy as np
import xarray as xr

from granflow.model.scene import Scene
from granflow.reduce.scaling import velocity_scale
from granflow.run.rundir import RunState, run_time_series
from granflow.run.simulate import Action as RunAction
from granflow.run.simulate import averaging_action

#: fixed parameters of the method (not config keys): allowed drift in multiples of the
#: batch-means error, batches per window, samples required in each window
N_SIGMA = 2.0
N_BATCHES = 5
MIN_SAMPLES = 10

REQUIRED_VARIABLES = ("surface_vx", "mean_vx", "vx_slab")

Action = Literal["continue", "average", "give_up"]


# ---- window statistics -------------------------------------------------------------------
@dataclass(frozen=True)
class WindowStats:
    """Means of one variable over the last two windows and the error of their difference."""

    mean_previous: float
    mean_last: float
    #: ``mean_last - mean_previous`` (signed, units of the variable)
    drift: float
    #: standard deviation of the detrended signal over both windows
    fluctuation: float
    #: batch-means standard error of ``drift``
    standard_error: float
    n_previous: int
    n_last: int

    def allowed_drift(self, drift_tolerance: float, n_sigma: float) -> float:
        return max(drift_tolerance * abs(self.mean_last), n_sigma * self.standard_error)

    def growing(self, drift_tolerance: float, n_sigma: float) -> bool:
        """Whether the magnitude grew by more than the allowed drift."""
        growth = abs(self.mean_last) - abs(self.mean_previous)
        return growth > self.allowed_drift(drift_tolerance, n_sigma)


def _time_values(ts: xr.Dataset | xr.DataArray) -> np.ndarray:
    if "time" not in ts.dims:
        raise ValueError(f"time series has dims {tuple(ts.dims)}; expected a 'time' dimension")
    return np.asarray(ts["time"].values, dtype=float)


def _window_masks(time: np.ndarray, window: float, count: int) -> list[np.ndarray]:
    """Boolean masks of ``count`` windows ending at ``time[-1]``, last window first."""
    t_end = time[-1]
    return [(time > t_end - (k + 1) * window) & (time <= t_end - k * window)
            for k in range(count)]


def window_stats(series: xr.DataArray, window: float, *, n_batches: int = N_BATCHES,
                 min_samples: int = MIN_SAMPLES) -> WindowStats | None:
    """Statistics of a 1-d ``time`` series over its last two windows of length ``window`` (s).

    Returns ``None`` when the series spans less than two windows or either window holds fewer
    than ``max(min_samples, n_batches)`` finite samples (non-finite samples are skipped).
    """
    if window <= 0:
        raise ValueError(f"window = {window!r} must be > 0 s")
    if series.ndim != 1:
        raise ValueError(f"{series.name!r} has dims {series.dims}; expected ('time',)")
    time = _time_values(series)
    if time.size < 2 or time[-1] - time[0] < 2 * window * (1 - 1e-9):
        return None
    values = np.asarray(series.values, dtype=float)
    last, prev = _window_masks(time, window, 2)
    finite = np.isfinite(values)
    last, prev = last & finite, prev & finite
    need = max(min_samples, n_batches)
    if last.sum() < need or prev.sum() < need:
        return None
    both = last | prev
    t_both, v_both = time[both], values[both]
    slope, intercept = np.polyfit(t_both - t_both.mean(), v_both, 1)
    residual = v_both - (intercept + slope * (t_both - t_both.mean()))
    in_last = last[both]
    batch_means = [chunk.mean() for part in (residual[~in_last], residual[in_last])
                   for chunk in np.array_split(part, n_batches)]
    s_b = float(np.std(batch_means, ddof=1))
    m1, m2 = float(values[prev].mean()), float(values[last].mean())
    return WindowStats(mean_previous=m1, mean_last=m2, drift=m2 - m1,
                       fluctuation=float(np.std(residual)),
                       standard_error=s_b * math.sqrt(2.0 / n_batches),
                       n_previous=int(prev.sum()), n_last=int(last.sum()))


def _window_means(series: xr.DataArray, window: float, min_samples: int) -> list[float]:
    """Means over consecutive windows back from the end, last first; stops at a sparse one."""
    time = _time_values(series)
    values = np.asarray(series.values, dtype=float)
    n_windows = int(math.floor((time[-1] - time[0]) / window + 1e-9))
    means = []
    for mask in _window_masks(time, window, n_windows):
        mask = mask & np.isfinite(values)
        if mask.sum() < min_samples:
            break
        means.append(float(values[mask].mean()))
    return means


# ---- verdict ------------------------------------------------------------------------------
@dataclass(frozen=True)
class SteadyVerdict:
    """Outcome of :func:`assess`. Velocities in m/s, times in s."""

    steady: bool
    #: True: flowing; False: arrested pile; None: undetermined (too short / non-finite)
    flowing: bool | None
    arrested: bool
    reason: str
    t_end: float
    window: float
    #: criterion (i) and (ii) separately (False when undetermined)
    stationary: bool = False
    uniform: bool = False
    #: last-window mean of surface_vx
    surface_vx: float = math.nan
    #: last-window mean of mean_vx
    mean_vx: float = math.nan
    #: signed change of the surface_vx window mean, and what (i) allows
    drift: float = math.nan
    drift_allowed: float = math.nan
    #: standard deviation of detrended surface_vx, and the batch-means error of ``drift``
    fluctuation: float = math.nan
    drift_standard_error: float = math.nan
    #: max_k |u_k - u| over the x-slabs, and what (ii) allows
    nonuniformity: float = math.nan
    nonuniformity_allowed: float = math.nan
    #: start of the run of whole windows (aligned to t_end) whose surface_vx mean lies within
    #: ``drift_allowed`` of the last one; None unless steady
    t_steady_from: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _check_dataset(ts: xr.Dataset) -> None:
    missing = [name for name in REQUIRED_VARIABLES if name not in ts]
    if missing:
        raise KeyError(f"time series lacks {missing}; needs {list(REQUIRED_VARIABLES)}")
    if "slab" not in ts["vx_slab"].dims:
        raise ValueError(f"vx_slab has dims {ts['vx_slab'].dims}; expected ('time', 'slab')")


def assess(ts: xr.Dataset, *, window: float, drift_tolerance: float,
           uniformity_tolerance: float, v_floor: float, n_sigma: float = N_SIGMA,
           n_batches: int = N_BATCHES,
           min_samples: int = MIN_SAMPLES) -> SteadyVerdict:
    """Apply the steady-state test of Section 2.2 to the end of a run's time series.

    Parameters
    ----------
    ts
        Time series with dimension ``time`` (s) and ``surface_vx``, ``mean_vx`` (m/s) and
        ``vx_slab(time, slab)`` (m/s).
    window
        Length (s) of each of the two compared windows; the last one is the averaging window.
    drift_tolerance
        Allowed change of the surface velocity between the windows relative to its last mean.
    uniformity_tolerance
        Allowed spread of the x-slab means relative to their average.
    v_floor
        Velocity (m/s) below which a pile counts as arrested, and the absolute floor of (ii).
    n_sigma
        Multiples of the batch-means standard error also allowed as drift.
    n_batches, min_samples
        Batches per window for the error estimate; samples required in each window.

    Returns
    -------
    SteadyVerdict
        ``steady`` is (i) and (ii), or an arrested pile; ``flowing`` is separate.
    """
    _check_settings(window=window, v_floor=v_floor, drift_tolerance=drift_tolerance,
                    uniformity_tolerance=uniformity_tolerance, n_sigma=n_sigma)
    _check_dataset(ts)
    time = _time_values(ts)
    t_end = float(time[-1]) if time.size else math.nan
    base = dict(t_end=t_end, window=window)
    kw = dict(n_batches=n_batches, min_samples=min_samples)
    surf = window_stats(ts["surface_vx"], window, **kw)
    bulk = window_stats(ts["mean_vx"], window, **kw)
    if surf is None or bulk is None:
        return SteadyVerdict(steady=False, flowing=None, arrested=False,
                             reason=_short_reason(ts, window), **base)

    last = _window_masks(time, window, 1)[0]
    slabs = ts["vx_slab"].isel(time=np.flatnonzero(last)).mean("time").values.astype(float)
    checked = (surf.mean_previous, surf.mean_last, surf.standard_error,
               bulk.mean_previous, bulk.mean_last, bulk.standard_error, *slabs)
    if not np.all(np.isfinite(checked)):
        return SteadyVerdict(steady=False, flowing=None, arrested=False,
                             reason="non-finite values in the last two windows", **base)

    u = float(slabs.mean())
    nonuniformity = float(np.max(np.abs(slabs - u)))
    nonuniformity_allowed = max(uniformity_tolerance * abs(u), v_floor)
    uniform = nonuniformity <= nonuniformity_allowed
    drift_allowed = surf.allowed_drift(drift_tolerance, n_sigma)
    stationary = abs(surf.drift) <= drift_allowed
    numbers = dict(stationary=stationary, uniform=uniform, surface_vx=surf.mean_last,
                   mean_vx=bulk.mean_last, drift=surf.drift, drift_allowed=drift_allowed,
                   fluctuation=surf.fluctuation, drift_standard_error=surf.standard_error,
                   nonuniformity=nonuniformity, nonuniformity_allowed=nonuniformity_allowed)

    slow = (abs(surf.mean_last) < v_floor and abs(bulk.mean_last) < v_floor
            and float(np.max(np.abs(slabs))) < v_floor)
    growing = (surf.growing(drift_tolerance, n_sigma)
               or bulk.growing(drift_tolerance, n_sigma))
    if slow and not growing:
        return SteadyVerdict(steady=True, flowing=False, arrested=True,
                             reason=f"steady, arrested: |v_x| < v_floor = {v_floor:g} m/s "
                                    "and not growing",
                             t_steady_from=_steady_from(ts["surface_vx"], window, drift_allowed,
                                                        min_samples),
                             **base, **numbers)

    problems = _problems(numbers, window, u)
    steady = not problems
    return SteadyVerdict(steady=steady, flowing=True, arrested=False,
                         reason="steady" if steady else "; ".join(problems),
                         t_steady_from=(_steady_from(ts["surface_vx"], window, drift_allowed,
                                                     min_samples) if steady else None),
                         **base, **numbers)


def _check_settings(*, window: float, v_floor: float, drift_tolerance: float,
                    uniformity_tolerance: float, n_sigma: float) -> None:
    """Refuse settings of :func:`assess` out of their range, naming them."""
    for key, value in (("window", window), ("v_floor", v_floor)):
        if not value > 0:
            raise ValueError(f"{key} = {value!r} must be > 0")
    for key, value in (("drift_tolerance", drift_tolerance),
                       ("uniformity_tolerance", uniformity_tolerance), ("n_sigma", n_sigma)):
        if not value >= 0:
            raise ValueError(f"{key} = {value!r} must be >= 0")


def _problems(numbers: Mapping[str, Any], window: float, u: float) -> list[str]:
    """Why a flowing pile is not steady (empty if it is), from :func:`assess`'s numbers."""
    n, out = numbers, []
    if not n["stationary"]:
        out.append(f"drifting: surface_vx mean changed by {n['drift']:+.3g} m/s between "
                   f"the last two {window:g} s windows (allowed {n['drift_allowed']:.3g})")
    if not n["uniform"]:
        out.append(f"non-uniform: x-slab means deviate by up to {n['nonuniformity']:.3g} m/s "
                   f"from their average {u:.3g} m/s (allowed {n['nonuniformity_allowed']:.3g})")
    return out


def _short_reason(ts: xr.Dataset, window: float) -> str:
    time = _time_values(ts)
    if time.size >= 2 and time[-1] - time[0] >= 2 * window * (1 - 1e-9):
        recent = time > time[-1] - 2 * window
        for name in ("surface_vx", "mean_vx"):
            if not np.all(np.isfinite(np.asarray(ts[name].values, dtype=float)[recent])):
                return "non-finite values in the last two windows"
    return "too short"


def _steady_from(series: xr.DataArray, window: float, band: float,
                 min_samples: int) -> float:
    """Start of the consecutive end-aligned windows whose means lie within ``band`` of the last."""
    means = _window_means(series, window, min_samples)
    count = 1
    while count < len(means) and abs(means[count] - means[0]) <= band:
        count += 1
    t_end = float(series["time"].values[-1])
    return t_end - max(count, 2) * window


def next_action(ts: xr.Dataset, *, t_flow: float, segment: float, max_time: float,
                min_flow_time: float, **criteria: Any) -> tuple[Action, SteadyVerdict]:
    """What a run should do next, and the verdict it rests on.

    Parameters
    ----------
    ts
        The run's time series since it was tilted (see :func:`assess`).
    t_flow
        Flow time reached since the tilt (s).
    segment
        Length (s) of the next segment: ``'give_up'`` as soon as it would pass ``max_time``.
    max_time
        Time limit (s) of the transient: a run that is not steady by then gives up, never
        hangs (``timing.max_time``).
    min_flow_time
        Earliest flow time (s) at which a run may be declared steady
        (``steady.min_flow_time``).
    **criteria
        Keyword arguments of :func:`assess`.

    Returns
    -------
    action : str
        ``'average'`` when steady (flowing or arrested: see ``verdict.flowing``) and
        ``t_flow >= min_flow_time``; ``'give_up'`` when not and ``t_flow + segment`` passes
        ``max_time``; ``'continue'`` otherwise.
    verdict : SteadyVerdict
    """
    verdict = assess(ts, **criteria)
    if verdict.steady and t_flow >= min_flow_time:
        return "average", verdict
    if t_flow + segment > max_time * (1 + 1e-9):
        return "give_up", verdict
    return "continue", verdict


# ---- the production controller ------------------------------------------------------------
@dataclass(frozen=True)
class SteadyCriteria:
    """The config's ``steady`` section (its defaults live in the config schema only)."""

    window: float
    drift_tolerance: float
    uniformity_tolerance: float
    v_floor_over_sqrt_gd: float
    min_flow_time: float

    def assess_kwargs(self, d: float) -> dict[str, float]:
        """Keyword arguments of :func:`assess` for beads of diameter ``d`` (m)."""
        return {"window": self.window, "drift_tolerance": self.drift_tolerance,
                "uniformity_tolerance": self.uniformity_tolerance,
                "v_floor": self.v_floor_over_sqrt_gd * velocity_scale(d)}


@dataclass
class SteadyController:
    """Continue while transient; average once steady; give up at ``timing.max_time``.

    Decides from the run's time series (:func:`granflow.run.rundir.run_time_series`)
    after the tilt with :func:`next_action`; a :class:`granflow.run.simulate.Controller`.
    """

    criteria: SteadyCriteria

    def after_segment(self, scene: Scene, run_dir: Path, state: RunState) -> RunAction:
        if state.averaging_since is not None:
            return averaging_action(scene, state)
        ts = run_time_series(scene, run_dir, state)
        ts = ts.sel(time=slice(state.t_settled + 1e-12, None))  # the flow after tilting
        c = self.criteria
        action, verdict = next_action(
            ts, t_flow=state.t_now - state.t_settled,
            segment=scene.steps(scene.timing.segment_time) * scene.dt,
            max_time=scene.timing.max_time, min_flow_time=c.min_flow_time,
            **c.assess_kwargs(scene.d))
        state.verdict = {"steady": bool(verdict.steady), "flowing": bool(verdict.flowing),
                         "reason": str(verdict.reason), "t": state.t_now}
        return action


def controller_for(criteria: Mapping[str, Any]) -> SteadyController:
    """The production controller with the config's ``steady`` section ``criteria``."""
    return SteadyController(SteadyCriteria(**criteria))
