"""Fits of the paper's laws: recovery of known parameters, uncertainties, failure modes."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from granflow.analysis import fits as F
from granflow.analysis import vy_envelope as E

SEED = 20190


def rng(k: int = 0) -> np.random.Generator:
    return np.random.default_rng(SEED + k)


def assert_recovers(res: F.FitResult, truth: dict[str, float], nsigma: float = 4.0) -> None:
    assert res.converged, res.message
    assert res.message == ""
    for name, true in truth.items():
        value, std = res.params[name], res.stds[name]
        assert np.isfinite(std) and std > 0, (name, std)
        assert abs(value - true) < nsigma * std, (name, value, std, true)


def assert_failed(res: F.FitResult, *words: str) -> None:
    assert not res.converged
    assert res.message
    for w in words:
        assert w in res.message, res.message
    assert res.params and all(math.isnan(v) for v in res.params.values())
    assert all(math.isnan(v) for v in res.stds.values())
    assert res.params.keys() == res.stds.keys()


# ------------------------------------------------------------------ synthetic data per law
# The laws are typed here from the paper's equations (not taken from the module under test).


def eq1_hstop(theta_deg, theta1_deg, theta2_deg, L):
    """Eq. 1 solved for h_stop/d: L ln[(tan θ2 − tan θ1)/(tan θ − tan θ1)]."""
    t, t1, t2 = (np.tan(np.radians(a)) for a in (np.asarray(theta_deg, float), theta1_deg,
                                                 theta2_deg))
    return L * np.log((t2 - t1) / (t - t1))


def eq4_bagnold(z, a, h):
    """Eq. 4: a [h^{3/2} − (h − z)^{3/2}]."""
    return a * (h**1.5 - (h - z) ** 1.5)


def eq7_profile(z, vs, xi, H, v0=0.0):
    """Eq. 7 (with a slip v0 at the bed): v0 + (vs − v0)(1 − e^{−z/ξ})/(1 − e^{−H/ξ})."""
    return v0 + (vs - v0) * (1 - np.exp(-z / xi)) / (1 - np.exp(-H / xi))


THETA = np.array([21.3, 21.6, 22.0, 22.5, 23.0, 24.0, 25.0, 26.0, 28.0, 30.0, 32.0, 33.0])
FLOW_TRUE = {"theta1_deg": 20.92, "theta2_deg": 33.56, "L": 4.73}


def flow_data(noise: float = 0.2, repeat: int = 1, k: int = 0):
    th = np.repeat(THETA, repeat)
    h = eq1_hstop(th, **FLOW_TRUE)
    return th, h + rng(k).normal(0, noise, th.size), np.full(th.size, noise)


def exp_data(noise: float = 0.01, n: int = 40, k: int = 1):
    z = np.linspace(0.5, 25.0, n)
    v = eq7_profile(z, 1.2, 5.0, 25.0)
    return z, v + rng(k).normal(0, noise, n)


def eq9_data(noise: float = 0.1, n: int = 300, k: int = 2):
    T = np.geomspace(1e-4, 1e-1, n)
    return T, 1.33 * T ** (2 / 3) * np.exp(rng(k).normal(0, noise, n))


def gamma_c_data(noise: float = 0.1, repeat: int = 1, k: int = 3):
    g = np.repeat([0.0, 0.05, 0.1, 0.15, 0.2, 0.25], repeat)
    return g, 8.0 * (1 - g / 0.28) + rng(k).normal(0, noise, g.size)


def vy_data(noise: float = 0.002, k: int = 4, n_phase: int = 4):
    phase = 2 * np.pi * np.arange(n_phase) / n_phase + 0.3
    z = np.arange(0.5, 25.0, 0.5)
    vy = 0.115 * np.exp(-0.112 * z)[None, :] * np.cos(phase[:, None] - 0.2 * z[None, :])
    vy = vy + rng(k).normal(0, noise, vy.shape)
    return xr.DataArray(vy, dims=("phase", "z"), coords={"phase": phase, "z": z})


# ------------------------------------------------------------------ recovery


def test_flow_rule_recovers_paper_parameters():
    th, h, err = flow_data()
    res = F.fit_flow_rule(th, h, err)
    assert_recovers(res, FLOW_TRUE)
    assert res.name.startswith("Eq. 1") and res.n_points == THETA.size and res.r2 > 0.99


def test_flow_rule_model_forms_agree():
    h = F.flow_rule_hstop(THETA, **FLOW_TRUE)
    # Eq. 1 as the paper writes it: tan θ = tan θ1 + (tan θ2 − tan θ1) exp(−h_stop/(L d))
    t1, t2 = np.tan(np.radians(FLOW_TRUE["theta1_deg"])), np.tan(np.radians(FLOW_TRUE["theta2_deg"]))
    np.testing.assert_allclose(t1 + (t2 - t1) * np.exp(-h / FLOW_TRUE["L"]),
                               np.tan(np.radians(THETA)))
    assert np.isnan(F.flow_rule_hstop(20.0, **FLOW_TRUE))


def test_flow_rule_unweighted_and_xarray_inputs():
    th, h, _ = flow_data(k=7)
    res = F.fit_flow_rule(xr.DataArray(th, dims="run"), xr.DataArray(h, dims="run"))
    assert_recovers(res, FLOW_TRUE)


def test_packing_fraction_c3d():
    theta = np.linspace(21, 32, 12)
    phi = 0.595 - 0.009 * (theta - 20.92) + rng(5).normal(0, 0.002, theta.size)
    res = F.fit_packing_fraction(theta, phi, theta_c_deg=20.92)
    assert_recovers(res, {"c3D": 0.009})
    assert res.extra["phi_max"] == 0.595


def test_bagnold_and_linear_profiles():
    z = np.linspace(0.5, 30, 40)
    v = eq4_bagnold(z, 0.05, 30.0) + rng(6).normal(0, 0.05, z.size)
    bag = F.fit_bagnold(z, v, h=30.0)
    lin = F.fit_linear_profile(z, v)
    assert_recovers(bag, {"a_bagnold": 0.05})
    assert F.better_profile(bag, lin) == "bagnold"
    v_lin = 0.1 * z + 0.2 + rng(6).normal(0, 0.05, z.size)
    lin2 = F.fit_linear_profile(z, v_lin)
    assert_recovers(lin2, {"b_linear": 0.1, "v0_linear": 0.2})
    assert F.better_profile(F.fit_bagnold(z, v_lin, h=30.0), lin2) == "linear"
    assert F.better_profile(F.failed("x", ["a"], "no"), lin2) == "linear"
    assert F.better_profile(F.failed("x", ["a"], "no"), F.failed("y", ["b"], "no")) == "none"


def test_bagnold_continues_flat_above_surface():
    assert F.bagnold_profile(12.0, 1.0, 10.0) == pytest.approx(10.0**1.5)
    z = np.linspace(0.0, 10.0, 7)
    np.testing.assert_allclose(F.bagnold_profile(z, 0.05, 10.0), eq4_bagnold(z, 0.05, 10.0))


def test_froude_scalings_eq5_eq6():
    x = np.linspace(2, 12, 20)  # h / h_stop_eff
    r = rng(9)
    fr_s = 0.18 * (x - 1) + r.normal(0, 0.01, x.size)
    ratio = 0.6 + r.normal(0, 0.02, x.size)
    surf = F.fit_froude_surface(x, fr_s)
    rat = F.fit_velocity_ratio(ratio * fr_s, fr_s)
    assert_recovers(surf, {"c_surface": 0.18})
    assert_recovers(rat, {"v_over_vs": 0.6})
    bt = F.beta_tilde_from_surface(surf, rat)
    assert bt.params["beta_tilde"] == pytest.approx(surf.params["c_surface"]
                                                    * rat.params["v_over_vs"])
    assert bt.stds["beta_tilde"] > max(0.6 * surf.stds["c_surface"],
                                       0.18 * rat.stds["v_over_vs"])
    assert_recovers(bt, {"beta_tilde": 0.108})
    direct = F.fit_beta_tilde(x, 0.108 * (x - 1) + r.normal(0, 0.01, x.size))
    assert_recovers(direct, {"beta_tilde_direct": 0.108})
    pq = F.fit_pouliquen(x, 0.136 * x + r.normal(0, 0.01, x.size))
    assert_recovers(pq, {"beta_pouliquen": 0.136})


def test_beta_tilde_from_failed_input_fails():
    surf = F.fit_froude_surface([2.0], [0.2])
    rat = F.fit_velocity_ratio([0.6, 0.6, 0.6], [1.0, 1.0, 1.0])
    assert_failed(F.beta_tilde_from_surface(surf, rat), "input fit failed")


def test_gamma_c():
    g, h = gamma_c_data()
    res = F.fit_gamma_c(g, h, np.full(g.size, 0.1))
    assert_recovers(res, {"Gamma_c": 0.28, "h0_over_d": 8.0})
    # zero deposits beyond Gamma_c are ignored, not fitted
    res0 = F.fit_gamma_c(np.r_[g, 0.3, 0.4], np.r_[h, 0.0, 0.0])
    assert res0.n_points == g.size and res0.params["Gamma_c"] == pytest.approx(
        res.params["Gamma_c"], rel=1e-6)


def test_exponential_profile_eq7():
    z, v = exp_data()
    res = F.fit_exponential_profile(z, v, H_over_d=25.0)
    assert_recovers(res, {"vs_over_sqrt_gd": 1.2, "xi_over_d": 5.0})
    assert F.exponential_profile(25.0, 1.2, 5.0, 25.0) == pytest.approx(1.2)
    np.testing.assert_allclose(F.exponential_profile(z, 1.2, 5.0, 25.0),
                               eq7_profile(z, 1.2, 5.0, 25.0))


def test_shear_rate_temperature_eq9():
    T, s = eq9_data()
    res = F.fit_shear_rate_temperature(T, s)
    assert_recovers(res, {"alpha": 1.33, "beta": 2 / 3})
    assert res.extra["space"] == "log" and res.name == "Eq. 9 shear rate vs temperature (loglog)"


def test_eq9_drops_non_positive_points():
    T, s = eq9_data()
    res = F.fit_shear_rate_temperature(np.r_[T, 0.0, 1e-2], np.r_[s, 1.0, -1.0])
    assert res.converged and res.n_points == T.size and res.extra["n_dropped"] == 2


def test_temperature_decay_eq10_window():
    z = np.arange(0.5, 25, 0.5)
    T = 3.0 * np.exp(-z / 6.0) * np.exp(rng(10).normal(0, 0.03, z.size))
    T[z < 2] *= 3.0  # hot bed layer: excluded by the window
    T[z > 22] *= 0.2  # surface layer
    inside = (z >= 2.0) & (z <= 22.0)   # the caller picks the bulk (as sweep_fits does)
    res = F.fit_temperature_decay(z[inside], T[inside])
    assert_recovers(res, {"ell_over_d": 6.0})
    bad = F.fit_temperature_decay(z, T)
    assert abs(bad.params["ell_over_d"] - 6.0) > 4 * bad.stds["ell_over_d"]


@pytest.mark.parametrize("method", ["rms", "max"])
def test_vy_envelope_eq12(method):
    # max |v_y| is biased (phase sampling below, noise above): it is checked to 2 % only
    da = vy_data(noise=0.002 if method == "rms" else 1e-4, n_phase=4 if method == "rms" else 64)
    res = E.fit_vy_envelope(da, method=method)
    truth = {"gamma_vy": 0.115, "kappa": 0.112, "delta_over_d": 1 / 0.112}
    if method == "rms":
        assert_recovers(res, truth)
    else:
        assert res.converged and res.params == pytest.approx(truth, rel=0.02)
    # numpy input with phases along axis 0 gives the same
    res_np = E.fit_vy_envelope(da.values, z_over_d=da["z"].values, method=method)
    assert res_np.params == pytest.approx(res.params)


def test_vy_envelope_rms_is_exact_for_four_phases():
    da = vy_data(noise=0.0)
    env = E.vy_envelope(da)
    xr.testing.assert_allclose(env, 0.115 * np.exp(-0.112 * da["z"]))
    assert E.vy_envelope(da, method="max").max() < env.max()


def test_xi_power_law():
    g = np.array([2.13, 2.5, 3.2, 4.0, 5.0, 6.4])
    xi = 10.0 / g * np.exp(rng(11).normal(0, 0.05, g.size))
    res = F.fit_xi_power_law(g, xi, xi_err=0.05 * xi)
    assert_recovers(res, {"xi_exponent": -1.0, "xi_prefactor": 10.0})


# ------------------------------------------------------------------ uncertainties shrink


def test_stds_shrink_with_more_points_and_less_noise():
    a = F.fit_flow_rule(*flow_data(noise=0.2))
    b = F.fit_flow_rule(*flow_data(noise=0.2, repeat=8))
    c = F.fit_flow_rule(*flow_data(noise=0.02))
    for p in FLOW_TRUE:
        assert b.stds[p] < a.stds[p] and c.stds[p] < a.stds[p]
    e1, e2 = F.fit_exponential_profile(*exp_data(n=20), 25.0), F.fit_exponential_profile(
        *exp_data(n=200), 25.0)
    assert e2.stds["xi_over_d"] < e1.stds["xi_over_d"]
    s1 = F.fit_shear_rate_temperature(*eq9_data(noise=0.1))
    s2 = F.fit_shear_rate_temperature(*eq9_data(noise=0.01))
    assert s2.stds["beta"] < s1.stds["beta"] and s2.stds["alpha"] < s1.stds["alpha"]
    g1, g2 = F.fit_gamma_c(*gamma_c_data()), F.fit_gamma_c(*gamma_c_data(repeat=10))
    assert g2.stds["Gamma_c"] < g1.stds["Gamma_c"]
    v1, v2 = E.fit_vy_envelope(vy_data(0.004)), E.fit_vy_envelope(vy_data(0.0005))
    assert v2.stds["kappa"] < v1.stds["kappa"]


def test_noise_free_linear_law_has_zero_std():
    x = np.linspace(1, 5, 5)
    res = F.fit_pouliquen(x, 0.136 * x)
    assert res.params["beta_pouliquen"] == pytest.approx(0.136)
    assert res.stds["beta_pouliquen"] == pytest.approx(0.0, abs=1e-12)


# ------------------------------------------------------------------ failures

NAN5 = np.full(5, np.nan)

TOO_FEW = {
    "flow_rule": lambda: F.fit_flow_rule([22, 25, 28], [10, 5, 3]),
    "packing": lambda: F.fit_packing_fraction([], [], 20.92),
    "bagnold": lambda: F.fit_bagnold([1.0], [0.1], 10.0),
    "linear": lambda: F.fit_linear_profile([1.0, 2.0], [0.1, 0.2]),
    "pouliquen": lambda: F.fit_pouliquen([2.0], [0.3]),
    "surface": lambda: F.fit_froude_surface([2.0], [0.2]),
    "beta_tilde": lambda: F.fit_beta_tilde([], []),
    "ratio": lambda: F.fit_velocity_ratio([0.6], [1.0]),
    "gamma_c": lambda: F.fit_gamma_c([0.0, 0.1], [8.0, 5.0]),
    "exponential": lambda: F.fit_exponential_profile([1.0, 2.0], [0.5, 0.7], 10.0),
    "eq9": lambda: F.fit_shear_rate_temperature([0.01, 0.02], [0.1, 0.2]),
    "eq10": lambda: F.fit_temperature_decay([1.0, 2.0], [1.0, 0.5]),
    "eq12": lambda: E.fit_vy_envelope(np.ones((4, 2)), z_over_d=[1.0, 2.0]),
    "xi": lambda: F.fit_xi_power_law([2.0, 3.0], [5.0, 3.0]),
}

ALL_NAN = {
    "flow_rule": lambda: F.fit_flow_rule(NAN5, NAN5),
    "packing": lambda: F.fit_packing_fraction(NAN5, NAN5, 20.92),
    "bagnold": lambda: F.fit_bagnold(NAN5, NAN5, 10.0),
    "linear": lambda: F.fit_linear_profile(NAN5, NAN5),
    "pouliquen": lambda: F.fit_pouliquen(NAN5, NAN5),
    "surface": lambda: F.fit_froude_surface(NAN5, NAN5),
    "beta_tilde": lambda: F.fit_beta_tilde(NAN5, NAN5),
    "ratio": lambda: F.fit_velocity_ratio(NAN5, NAN5),
    "gamma_c": lambda: F.fit_gamma_c(NAN5, NAN5),
    "exponential": lambda: F.fit_exponential_profile(NAN5, NAN5, 10.0),
    "eq9": lambda: F.fit_shear_rate_temperature(NAN5, NAN5),
    "eq10": lambda: F.fit_temperature_decay(NAN5, NAN5),
    "eq12": lambda: E.fit_vy_envelope(np.full((4, 5), np.nan), z_over_d=np.arange(5.0)),
    "xi": lambda: F.fit_xi_power_law(NAN5, NAN5),
}


@pytest.mark.parametrize("law", sorted(TOO_FEW))
def test_too_few_points_fail(law):
    assert_failed(TOO_FEW[law]())


@pytest.mark.parametrize("law", sorted(ALL_NAN))
def test_all_nan_fails(law):
    res = ALL_NAN[law]()
    assert_failed(res)
    assert res.n_points == 0


def test_too_few_message_names_counts():
    assert_failed(TOO_FEW["flow_rule"](), "too few points", "3")


z_lin = np.linspace(0.5, 25, 30)

UNREACHABLE = {
    # h_stop increasing with theta: no flow rule reaches it
    "flow_rule": (lambda: F.fit_flow_rule(THETA, np.linspace(1, 20, THETA.size)), "bound"),
    # deposits growing with Gamma: Gamma_c unreachable
    "gamma_c": (lambda: F.fit_gamma_c([0, 0.1, 0.2, 0.3], [5, 6, 7, 8.2]), "unreachable"),
    # a perfectly linear profile: xi runs to its upper bound
    "exponential": (lambda: F.fit_exponential_profile(z_lin, 0.05 * z_lin, 25.0), "bound"),
    # temperature growing with z
    "eq10": (lambda: F.fit_temperature_decay(z_lin, np.exp(z_lin / 5)), "does not decay"),
    # growing envelope
    "eq12": (lambda: E.fit_vy_envelope(np.exp(0.1 * z_lin)[None, :] * [[1.0], [-1.0]],
                                       z_over_d=z_lin), "does not decay"),
    # all temperatures equal: beta undetermined
    "eq9": (lambda: F.fit_shear_rate_temperature(np.full(6, 0.01), np.arange(1.0, 7.0)),
            "same temperature"),
    # no positive values at all
    "xi": (lambda: F.fit_xi_power_law([1, 2, 3], [-1, -2, -3]), "too few"),
    "linear": (lambda: F.fit_linear_profile(np.full(5, 2.0), np.arange(5.0)), "same height"),
    "bagnold_h": (lambda: F.fit_bagnold(z_lin, z_lin, h=-1.0), "must be > 0"),
}


@pytest.mark.parametrize("law", sorted(UNREACHABLE))
def test_unreachable_data_fail(law):
    make, word = UNREACHABLE[law]
    assert_failed(make(), word)


@pytest.mark.parametrize("shape", ["saturating", "straight", "flat"])
def test_flow_rule_parameter_at_bound_is_failure(shape):
    # deposits that saturate instead of diverging, fall on a straight line, or do not depend
    # on theta: the best "fit" sits on a bound (theta1 -> 0, theta2 -> max theta or 90 deg)
    th = np.linspace(22, 32, 10)
    h = {"saturating": np.where(th < 24, 30.0, eq1_hstop(th, **FLOW_TRUE)),
         "straight": 20 - (th - 22) * 1.9, "flat": np.full(th.size, 5.0)}[shape]
    assert_failed(F.fit_flow_rule(th, h), "bound")


def test_failed_result_helpers():
    res = F.failed("Eq. 7 exponential profile", ["vs_over_sqrt_gd", "xi_over_d"], "why", 3)
    assert math.isnan(res.r2_adjusted) and res.n_points == 3
    assert E.fit_vy_envelope(np.ones((4, 5))).message.startswith("z_over_d not given")
    with pytest.raises(ValueError):
        E.vy_envelope(np.ones((4, 5)), method="mean")


def test_as_dict_round_trips_values():
    res = F.fit_pouliquen([1.0, 2.0, 3.0], [0.14, 0.27, 0.41])
    d = res.as_dict()
    assert d["params"] == res.params and d["converged"] and "covariance" not in d["extra"]


@pytest.mark.parametrize("call", [
    lambda: F.fit_flow_rule([22, 23, 24], [5, 4]),
    lambda: F.fit_bagnold([1, 2], [1, 2], "x"),
    lambda: F.fit_gamma_c([0, 0.1, 0.2], [[1, 2], [3, 4]]),
    lambda: E.fit_vy_envelope(np.ones(5), z_over_d=np.arange(5.0)),
    lambda: F.fit_shear_rate_temperature("abc", [1.0]),
])
def test_bad_input_never_raises(call):
    assert_failed(call())


# ---- Eq. 12 clear of its noise floor, Eq. 7 with slip --------------------------------------
Z_ENV = np.arange(0.25, 25.0, 0.5)
PHASES4 = np.arange(4) * np.pi / 2


@pytest.mark.parametrize("kind,floor", [(k, f) for k in ("quadrature", "noise")
                                         for f in (0.005, 0.01, 0.03)]
                         + [("added", 0.005), ("added", 0.01)])
def test_eq12_envelope_clear_of_noise_floor(kind, floor):
    """0.3 exp(-0.1 z/d) plus a floor returns kappa = 0.1 within 5 %: the floor as noise in
    the phase means (in quadrature, the rms envelope of a noisy wave), as random noise of
    that rms on the four phase samples, or added to the amplitude (floor <= 0.01: an added
    0.03 is 10 % of the signal at the bed, not a noise floor)."""
    sig = 0.3 * np.exp(-0.1 * Z_ENV)
    if kind == "quadrature":
        amp = np.sqrt(sig ** 2 + floor ** 2)
        vy = amp[None, :] * np.cos(PHASES4)[:, None]
    elif kind == "added":
        vy = (sig + floor)[None, :] * np.cos(PHASES4)[:, None]
    else:
        rng = np.random.default_rng(4)
        vy = sig[None, :] * np.cos(PHASES4)[:, None] + rng.normal(
            0, floor / np.sqrt(2), (4, Z_ENV.size))
    fit = E.fit_vy_envelope_clear(vy, z_over_d=Z_ENV)
    assert fit.converged, fit.message
    assert fit.value("kappa") == pytest.approx(0.1, rel=0.05)
    assert fit.value("gamma_vy") == pytest.approx(0.3, rel=0.1)
    assert fit.extra["vy_floor"] > 0
    lo, hi = fit.extra["z_window"]
    assert lo == Z_ENV[0] and hi < Z_ENV[-1] or floor <= 0.005


def test_eq12_floor_biases_the_plain_fit():
    # the plain fit on the whole envelope with a floor: the bias the clear fit removes
    sig = 0.3 * np.exp(-0.1 * Z_ENV)
    vy = np.sqrt(sig ** 2 + 0.03 ** 2)[None, :] * np.cos(PHASES4)[:, None]
    plain = E.fit_vy_envelope(vy, z_over_d=Z_ENV)
    assert plain.value("kappa") < 0.095
    assert E.fit_vy_envelope_clear(vy, z_over_d=Z_ENV).value("kappa") == pytest.approx(
        0.1, rel=1e-3)


def test_eq12_without_floor_uses_every_point():
    vy = (0.3 * np.exp(-0.1 * Z_ENV))[None, :] * np.cos(PHASES4)[:, None]
    fit = E.fit_vy_envelope_clear(vy, z_over_d=Z_ENV)
    assert fit.value("kappa") == pytest.approx(0.1, rel=1e-4)
    assert fit.n_points >= Z_ENV.size - 1


def test_eq7_with_slip_recovers_slip_and_xi():
    H = 25.0
    z = np.arange(0.25, H, 0.5)
    v = eq7_profile(z, 0.4, 5.0, H, v0=0.05)
    noisy = v + np.random.default_rng(2).normal(0, 0.002, z.size)
    fit = F.fit_exponential_profile_slip(z, noisy, H)
    assert_recovers(fit, {"v0_slip_over_sqrt_gd": 0.05, "vs_slip_over_sqrt_gd": 0.4,
                          "xi_slip_over_d": 5.0})
    assert fit.value("xi_slip_over_d") == pytest.approx(5.0, rel=0.05)
    # without slip the slip fit returns v0 = 0 and the no-slip xi
    v0 = eq7_profile(z, 0.4, 5.0, H)
    f0 = F.fit_exponential_profile_slip(z, v0, H)
    assert abs(f0.value("v0_slip_over_sqrt_gd")) < 1e-6
    assert f0.value("xi_slip_over_d") == pytest.approx(
        F.fit_exponential_profile(z, v0, H).value("xi_over_d"), rel=1e-4)
    # a slipping profile fitted without slip gives a different xi
    assert F.fit_exponential_profile(z, v, H).value("xi_over_d") != pytest.approx(5.0, rel=0.02)
