"""Steady-state test (paper Sec. 2.2) on synthetic time series with known answers."""

import json

import numpy as np
import pytest
import xarray as xr

from granflow.run import steady

DT = 0.01  # s between samples
N_SLAB = 10
CRITERIA = dict(window=0.5, drift_tolerance=0.02, uniformity_tolerance=0.05, v_floor=2.5e-3)


def make_ts(surface, *, t_max=6.0, noise=0.0, slab_offsets=None, seed=0):
    """Dataset of the granflow time-series contract, with v_x(t) = surface(t) everywhere."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, t_max + DT / 2, DT)
    v = surface(t)
    surf = v + noise * rng.standard_normal(t.size)
    slab = v[:, None] * np.ones(N_SLAB) + noise * rng.standard_normal((t.size, N_SLAB))
    if slab_offsets is not None:
        slab = slab + np.asarray(slab_offsets)[None, :] * np.abs(v)[:, None]
    mean = 0.6 * v + noise * rng.standard_normal(t.size) / 3
    return xr.Dataset(
        {"surface_vx": ("time", surf), "mean_vx": ("time", mean),
         "kinetic_energy": ("time", 0.5 * mean**2), "free_surface": ("time", 0.15 + 0 * t),
         "vx_slab": (("time", "slab"), slab)},
        coords={"time": ("time", t, {"units": "s"}), "slab": np.arange(N_SLAB)})


def relax(v_inf=0.3, tau=0.5):
    return lambda t: v_inf * (1 - np.exp(-t / tau))


def upto(ts, t_end):
    return ts.sel(time=slice(None, t_end + 1e-9))


def test_relaxing_flow_becomes_steady_only_after_transient():
    ts = make_ts(relax(), noise=0.003)
    early = steady.assess(upto(ts, 1.5), **CRITERIA)
    assert not early.steady and early.flowing and "drifting" in early.reason
    late = steady.assess(ts, **CRITERIA)
    assert late.steady and late.flowing and not late.arrested and late.reason == "steady"
    assert late.surface_vx == pytest.approx(0.3, rel=0.01)
    # 0.3 exp(-t/0.5) falls below 2 % of 0.3 at t ~ 2 s: steadiness starts after that
    assert 1.5 <= late.t_steady_from <= 5.0
    first = next(t for t in np.arange(1.0, 6.01, 0.25)
                 if steady.assess(upto(ts, t), **CRITERIA).steady)
    assert 2.0 <= first <= 4.0


def test_linear_drift_is_never_steady():
    ts = make_ts(lambda t: 0.1 + 0.05 * t, noise=0.005)
    for t_end in np.arange(1.0, 6.01, 0.5):
        verdict = steady.assess(upto(ts, t_end), **CRITERIA)
        assert not verdict.steady and verdict.flowing and not verdict.stationary
        assert verdict.drift == pytest.approx(0.025, rel=0.2)


def test_noise_only_plateau_is_steady():
    for seed in range(5):
        ts = make_ts(lambda t: 0.2 + 0 * t, noise=0.02, seed=seed)
        verdict = steady.assess(ts, **CRITERIA)
        assert verdict.steady and verdict.stationary and verdict.uniform, verdict.reason
        assert verdict.fluctuation == pytest.approx(0.02, rel=0.2)


def test_noise_dominated_slow_plateau_passes_on_standard_error():
    # mean 0.01 m/s, noise 0.01: 2 % of the mean is far below the noise, 2 se is not
    ts = make_ts(lambda t: 0.01 + 0 * t, noise=0.01, seed=3)
    verdict = steady.assess(ts, **CRITERIA)
    assert verdict.stationary
    assert verdict.drift_allowed == pytest.approx(2 * verdict.drift_standard_error)


def test_nonuniform_slabs_fail_uniformity():
    offsets = np.linspace(-0.2, 0.2, N_SLAB)  # +-20 % along x
    ts = make_ts(lambda t: 0.2 + 0 * t, noise=0.002, slab_offsets=offsets)
    verdict = steady.assess(ts, **CRITERIA)
    assert verdict.stationary and not verdict.uniform and not verdict.steady
    assert "non-uniform" in verdict.reason
    assert verdict.nonuniformity == pytest.approx(0.04, rel=0.1)
    assert verdict.nonuniformity_allowed == pytest.approx(0.01, rel=0.05)


def test_arrested_pile_is_steady_but_not_flowing():
    ts = make_ts(lambda t: 0.1 * np.exp(-t / 0.3), noise=1e-5)
    verdict = steady.assess(ts, **CRITERIA)
    assert verdict.steady and verdict.arrested and verdict.flowing is False
    assert verdict.reason.startswith("steady, arrested")


def test_slow_start_from_rest_is_not_arrested():
    # below v_floor but accelerating: must keep running
    ts = make_ts(lambda t: 1e-3 * t**2 / 36, noise=1e-6)
    verdict = steady.assess(ts, **CRITERIA)
    assert not verdict.arrested and not verdict.steady


def test_too_short_series():
    ts = make_ts(lambda t: 0.2 + 0 * t, t_max=0.9)
    verdict = steady.assess(ts, **CRITERIA)
    assert not verdict.steady and verdict.reason == "too short" and verdict.flowing is None


def test_non_finite_values():
    ts = make_ts(lambda t: 0.2 + 0 * t, noise=0.01)
    ts["surface_vx"][-3] = np.nan  # one snapshot without surface beads: skipped
    ts["vx_slab"][-5, 2] = np.nan  # one empty slab in one snapshot: skipped
    assert steady.assess(ts, **CRITERIA).steady
    ts["surface_vx"][-60:] = np.nan
    verdict = steady.assess(ts, **CRITERIA)
    assert not verdict.steady and "non-finite" in verdict.reason
    ts = make_ts(lambda t: 0.2 + 0 * t, noise=0.01)
    ts["vx_slab"][-60:, 1] = np.nan  # a slab empty over the whole last window
    verdict = steady.assess(ts, **CRITERIA)
    assert not verdict.steady and "non-finite" in verdict.reason


def test_missing_variable_is_named():
    ts = make_ts(lambda t: 0.2 + 0 * t).drop_vars("vx_slab")
    with pytest.raises(KeyError, match="vx_slab"):
        steady.assess(ts, **CRITERIA)


def test_next_action():
    """Average once steady (and past min_flow_time); give up when the next segment would
    pass max_time; continue otherwise."""
    def act(ts, max_time, min_flow_time=0.0, segment=0.49):
        action, verdict = steady.next_action(ts, t_flow=float(ts["time"][-1]), segment=segment,
                                             max_time=max_time, min_flow_time=min_flow_time,
                                             **CRITERIA)
        return action

    accelerating = make_ts(lambda t: 2.0 * t, t_max=3.0, noise=0.01)  # theta = 45 deg
    assert act(accelerating, max_time=6.0) == "continue"
    assert act(accelerating, max_time=3.0) == "give_up"
    assert act(accelerating, max_time=3.3) == "give_up"  # 3.0 + 0.49 > 3.3
    assert act(accelerating, max_time=3.3, segment=0.25) == "continue"
    flowing = make_ts(relax(), noise=0.003)
    assert act(flowing, max_time=6.0) == "average"
    assert act(flowing, max_time=10.0, min_flow_time=8.0) == "continue"
    at_rest = make_ts(lambda t: 0 * t, t_max=2.0)  # theta = 0 deg
    assert act(at_rest, max_time=6.0) == "average"
    action, verdict = steady.next_action(make_ts(lambda t: 0 * t, t_max=0.5), t_flow=0.5,
                                         segment=0.49, max_time=0.5, min_flow_time=0.0,
                                         **CRITERIA)
    assert action == "give_up" and verdict.reason == "too short"


def test_verdict_to_dict_is_plain():
    verdict = steady.assess(make_ts(relax(), noise=0.003), **CRITERIA)
    d = verdict.to_dict()
    json.dumps(d)
    assert d["steady"] is True and set(d) >= {"drift", "fluctuation", "nonuniformity",
                                              "t_steady_from", "reason"}
