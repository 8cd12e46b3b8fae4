"""Eq. 1 with the h_stop bounds as censored points (granflow.analysis.fits.fit_flow_rule_censored):
known θ1, θ2 and L recovered from synthetic values plus upper bounds."""

from __future__ import annotations

import numpy as np
import pytest

from granflow.analysis import fits as F
from granflow.analysis.laws import flow_rule_hstop

TRUE = (20.92, 33.56, 4.73)        # the paper's Γ = 0 flow rule


def draw(seed: int):
    rng = np.random.default_rng(seed)
    theta = np.array([21.3, 21.6, 22.0, 22.5, 23.0, 24.0])
    h = flow_rule_hstop(theta, *TRUE)
    err = np.full(theta.size, 0.3)
    return theta, h + err * rng.standard_normal(theta.size), err


def test_upper_bounds_recover_the_flow_rule():
    theta, h, err = draw(1)
    # at 28-33 deg only "< 3.1d", "< 1.8d" or "< 1.6d" is known: the lowest probe flowed
    ut = np.array([28.0, 30.0, 31.0, 32.0, 33.0])
    uh = np.array([3.1, 1.8, 1.6, 1.6, 1.6])
    assert np.all(flow_rule_hstop(ut, *TRUE) < uh)          # the bounds are true
    f = F.fit_flow_rule_censored(theta, h, err, ut, uh)
    assert f.converged, f.message
    assert f.extra["n_upper"] == ut.size and f.n_points == theta.size
    for p, v, tol in zip(("theta1_deg", "theta2_deg", "L"), TRUE, (0.3, 2.5, 0.25 * 4.73)):
        assert f.value(p) == pytest.approx(v, abs=tol), p
        assert 0 < f.std(p) < 5 * tol
    # the bounds are information: the same values alone leave theta2 and L loose
    free = F.fit_flow_rule(theta, h, err)
    assert not free.converged or free.std("theta2_deg") > f.std("theta2_deg")


def test_a_violated_bound_pulls_the_curve_down():
    theta, h, err = draw(2)
    ut, uh = np.array([26.0, 28.0]), np.array([1.0, 0.5])   # far below the true curve
    loose = F.fit_flow_rule_censored(theta, h, err, ut + 10, uh + 50)
    tight = F.fit_flow_rule_censored(theta, h, err, ut, uh)
    assert loose.converged and tight.converged
    def at(f):
        return flow_rule_hstop(27.0, *(f.value(p) for p in ("theta1_deg", "theta2_deg", "L")))

    assert at(tight) < at(loose)


def test_refuses_without_half_widths_and_with_too_few_values():
    theta, h, err = draw(3)
    f = F.fit_flow_rule_censored(theta, h, None, [30.0], [1.6])
    assert not f.converged and "half widths" in f.message
    g = F.fit_flow_rule_censored(theta[:2], h[:2], err[:2], [30.0, 31.0], [1.6, 1.6])
    assert not g.converged and "too few points" in g.message
    assert all(np.isnan(v) for v in g.params.values())
