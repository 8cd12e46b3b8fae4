"""The phase diagram: config refusals, chains, the dataset, the h_stop crossings, Fig. 1."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
import xarray as xr
from helpers import resolve_config

from granflow.core.errors import ConfigError
from granflow.model import cost
from granflow.model import phase as gphase
from granflow.present.figures.phase import boundary_line, fig01
from granflow.run import chain, chain_run
from granflow.run import phase as rphase

GOOD = {"theta_c": 21.5, "h_over_d": [10], "protocols": {"rest": [17, 19, 21], "flow": [19]},
        "gamma_min": 0.05, "gamma_max": 6.4, "tolerance": 0.25, "seeds": [1, 2]}


def _config(user, **phase):
    cfg = copy.deepcopy(user)
    cfg["phase"] = {**copy.deepcopy(GOOD), **phase}
    return cfg


def test_shipped_quick_phase_section_is_valid(user):
    cfg = resolve_config(user)
    chains = gphase.chains(cfg)
    # six angles from rest, three from flow, two seeds: the acceptance's minimum
    assert len({c.theta for c in chains if c.protocol == "rest"}) >= 6
    assert len({c.theta for c in chains if c.protocol == "flow"}) >= 3
    assert len({c.seed for c in chains}) >= 2
    assert all(c.theta < cfg["phase"]["theta_c"] for c in chains)


@pytest.mark.parametrize("phase, key", [
    ({"protocols": {"rest": [17, 22.5], "flow": [19]}}, "phase.protocols.rest"),
    ({"protocols": {"rest": [17], "flow": [21.5]}}, "phase.protocols.flow"),
    ({"h_over_d": [40]}, "phase.h_over_d"),
    ({"h_over_d": [0.2]}, "phase.h_over_d"),
    ({"tolerance": 0}, "phase.tolerance"),
    ({"tolerance": -0.1}, "phase.tolerance"),
    ({"gamma_min": 2.0, "gamma_max": 1.0}, "phase.gamma_min"),
    ({"gamma_min": 0}, "phase.gamma_min"),
    ({"seeds": []}, "phase.seeds"),
    ({"protocols": {"sideways": [17]}}, "phase.protocols"),
])
def test_bad_phase_config_is_refused_naming_the_key(user, phase, key):
    with pytest.raises(ConfigError) as err:
        resolve_config(_config(user, **phase))
    assert f"'{key}'" in str(err.value) or f"config key '{key}" in str(err.value)


def test_theta_above_theta_c_names_the_value_and_the_limit(user):
    with pytest.raises(ConfigError, match=r"phase.protocols.rest' = 23.*below phase.theta_c "
                                          r"= 21.5"):
        resolve_config(_config(user, protocols={"rest": [23], "flow": []}))


def test_h_outside_the_probe_range_names_the_range(user):
    with pytest.raises(ConfigError, match=r"phase.h_over_d' = 25.*\[0.5, 20\]"):
        resolve_config(_config(user, h_over_d=[25]))


def test_chains_and_their_scenes(user):
    cfg = resolve_config(_config(user))
    chains = gphase.chains(cfg)
    assert len(chains) == (3 + 1) * 2
    c = chains[0]
    assert c.name == "h~10/theta~17/protocol~rest/seed~1"
    rest = gphase.scene(cfg, c, 0.0, fresh=True)
    assert rest.timing.launch_theta == 0.0 and not rest.vibration.active  # a pile at rest
    assert rest.timing.max_time == cfg["hstop"]["probe_time"]
    flow = next(x for x in chains if x.protocol == "flow" and x.seed == 2)
    start = gphase.scene(cfg, flow, 6.4, fresh=True)
    assert start.launched and start.vibration.gamma == 6.4 and start.seed == 2
    assert gphase.scene(cfg, flow, 0.5, fresh=False).vibration.active
    assert rest.n_particles == gphase.n_beads(cfg, c) == 1250  # 10d on the 10d x 10d base
    assert gphase.chain_from_wildcards(cfg, c.wildcards) == c
    # a chain job's params (its search and probe keys only) make the same scenes
    small = gphase.chain_config(cfg)
    assert set(small["phase"]) == set(gphase.SEARCH_KEYS)
    assert gphase.scene(small, flow, 0.5, fresh=False) == gphase.scene(cfg, flow, 0.5,
                                                                       fresh=False)


def test_expected_probes_agree(user):
    cfg = resolve_config(_config(user))
    ph = cfg["phase"]
    plan = chain.GammaPlan("rest", ph["gamma_min"], ph["gamma_max"], ph["tolerance"])
    assert gphase.expected_probes(cfg) == min(ph["max_probes"], plan.expected_probes())


def test_estimate_prices_the_phase_section(user):
    cfg = resolve_config(_config(user))
    est = cost.phase_estimate(cfg, "upper")
    low = cost.phase_estimate(cfg, "lower")
    n = len(gphase.chains(cfg))
    assert est.rules["phase_chain"].jobs == n
    assert 0 < low.core_seconds < est.core_seconds
    assert est.critical_path_s > 0
    text = cost.format_phase_estimate(cfg, [est, low])
    assert "snakemake phase" in text and f"{n} chains" in text


# ---- the dataset and the h_stop crossings ------------------------------------------------
def _summary(theta, protocol, seed, kind="value", lo=0.4, hi=0.48):
    g = (lo + hi) / 2 if kind == "value" else (hi if kind == "upper_bound" else lo)
    return {"h_over_d": 10.0, "theta": theta, "protocol": protocol, "seed": seed,
            "lambda_over_d": 3.0, "status": "converged", "kind": kind, "gamma_a": g,
            "half_width": (hi - lo) / 2 if kind == "value" else math.nan,
            "gamma_lo": lo if kind != "upper_bound" else math.nan,
            "gamma_hi": hi if kind != "lower_bound" else math.nan, "n_probes": 6,
            "n_undecided": 0, "simulated_time": 12.0, "wall_seconds": 100.0,
            "core_seconds": 100.0, "probes": []}


def _synthetic_phase():
    s = []
    for theta, (lo, hi) in {17: (1.0, 1.2), 19: (0.4, 0.48), 21: (0.05, 0.06)}.items():
        for seed, f in ((1, 1.0), (2, 1.1)):
            s.append(_summary(theta, "rest", seed, lo=lo * f, hi=hi * f))
    s.append(_summary(19, "flow", 1, lo=0.2, hi=0.24))
    s.append(_summary(19, "flow", 2, kind="upper_bound", lo=math.nan, hi=0.05))
    return rphase.collect(s, theta_c=21.5)


def test_collect_has_brackets_realizations_cost_and_units():
    ds = _synthetic_phase()
    assert ds.sizes["chain"] == 8 and ds.sizes["point"] == 4
    for name, var in ds.variables.items():
        assert "units" in var.attrs, name
    i = [k for k in range(4) if ds["point_theta"].values[k] == 19
         and ds["point_protocol"].values[k] == "rest"][0]
    assert ds["n_realizations"].values[i] == 2
    assert ds["point_gamma_a"].values[i] == pytest.approx((0.44 + 0.484) / 2)
    assert ds["point_gamma_lo"].values[i] == pytest.approx(0.4)
    assert ds["point_gamma_hi"].values[i] == pytest.approx(0.528)
    j = [k for k in range(4) if ds["point_protocol"].values[k] == "flow"][0]
    assert ds["n_realizations"].values[j] == 1 and ds["n_chains"].values[j] == 2
    assert math.isnan(ds["point_gamma_a_std"].values[j])
    assert float(ds["core_seconds"].sum()) == 800.0


def _synthetic_hstop(seed_coord=True):
    # h_stop(theta, Gamma) on a grid: 10d is crossed at theta = 21.5 for Gamma = 0 and at
    # Gamma = 0.1 for theta = 21
    rows = [(21, 0.0, 14.0, 0.4), (21, 0.21, 6.0, 0.4), (22, 0.0, 6.0, 0.4),
            (22, 0.21, 3.0, 0.4), (20, 0.0, 20.0, math.nan), (23, 0.13, 10.2, 0.4)]
    kinds = ["value", "value", "value", "value", "lower_bound", "value"]
    ds = xr.Dataset({"h_stop_over_d": ("case", [r[2] for r in rows]),
                     "half_width_over_d": ("case", [r[3] for r in rows]),
                     "kind": ("case", kinds)},
                    coords={"theta": ("case", [float(r[0]) for r in rows]),
                            "gamma": ("case", [r[1] for r in rows]),
                            "lambda_over_d": ("case", [3.0] * len(rows))})
    if seed_coord:
        ds = ds.assign_coords(seed=("case", [1] * len(rows)))
    return ds


@pytest.mark.parametrize("seed_coord", [True, False])
def test_hstop_crossings_known_answer(seed_coord):
    hs = _synthetic_hstop(seed_coord)
    cross = {(c["theta"], c["kind"]): c for c in rphase.hstop_crossings(hs, 10.0)}
    c21 = cross[(21.0, "between")]
    assert (c21["gamma_lo"], c21["gamma_hi"]) == (0.0, 0.21)
    assert c21["gamma"] == pytest.approx(0.105)
    assert cross[(23.0, "at_h")]["gamma"] == 0.13  # 10.2 +- 0.4 holds 10
    tc = rphase.theta_c_at(hs, 10.0)
    assert tc["theta_c"] == pytest.approx(21.5)
    assert (tc["theta_lo"], tc["theta_hi"]) == (21.0, 22.0)
    assert rphase.theta_c_at(hs, 30.0) is None  # every pile of 30d flows: no crossing


def test_boundary_line_reaches_zero_at_theta_c():
    rest = [{"theta": 17.0, "gamma": 1.1}, {"theta": 19.0, "gamma": 0.45}]
    flow = [{"theta": 19.0, "gamma": 0.2}, {"theta": 20.0, "gamma": 0.1}]
    t, g = boundary_line(rest, flow, 21.5)
    assert list(t) == [17.0, 19.0, 20.0, 21.5]
    assert list(g) == [1.1, 0.45, 0.1, 0.0]  # rest where measured, flow elsewhere


def test_fig01_from_a_synthetic_phase_dataset(tmp_path):
    phase_path = tmp_path / "phase.nc"
    _synthetic_phase().to_netcdf(phase_path)
    with xr.open_dataset(phase_path) as ds:
        paths = fig01(ds.load(), _synthetic_hstop(), tmp_path / "figures")
    assert [p.name for p in paths] == ["fig01.png", "fig01.pdf"]
    for p in paths:
        assert p.stat().st_size > 5000
        assert not p.with_name(p.name + ".part").exists()
    # without h_stop chains the diagram is still drawn (theta_c from the config)
    assert fig01(_synthetic_phase(), None, tmp_path / "bare")[0].exists()


def _stand_in(gamma_a, calls=None):
    """A Gamma chain's runner whose pile flows iff Gamma >= gamma_a."""
    def run(ch, scene, run_dir, source, log):
        g = scene.vibration.gamma if scene.vibration.active else 0.0
        if calls is not None:
            calls.append(g)
        run_dir.mkdir(parents=True)
        return chain_run.ProbeOutcome(verdict="flowing" if g >= gamma_a else "arrested",
                                      t_arrest=None, h_over_d=9.5, reason="stand-in",
                                      simulated_time=2.0, wall_seconds=10.0, cpu_seconds=9.0)
    return run


def _gamma_chain(user, root, runner, **phase):
    cfg = resolve_config(_config(user, **phase))
    c = gphase.chains(cfg)[2]  # theta 19 from rest, seed 1
    return rphase.GammaChain.of(root, gphase.chain_config(cfg), c, runner=runner), c


def test_summary_of_a_finished_chain(user, tmp_path):
    ch, c = _gamma_chain(user, tmp_path, _stand_in(0.7))
    last = chain_run.run_chain(ch, log=lambda s: None)
    out = rphase.summary(last, chain=c.__dict__, mpi_ranks=2)
    assert out["kind"] == "value" and out["gamma_lo"] < 0.7 <= out["gamma_hi"]
    assert out["status"] == "converged" and out["n_probes"] == len(out["probes"])
    assert out["wall_seconds"] == 10.0 * len(out["probes"])
    assert out["core_seconds"] == 2 * out["wall_seconds"]
    assert np.isfinite(out["gamma_a"])
    assert out["probes"][0]["gamma"] == 0.0 and out["probes"][0]["source"] is None


def test_run_chain_resumes_and_restarts_under_other_settings(user, tmp_path):
    calls = []
    out = tmp_path / "chain"
    ch, _ = _gamma_chain(user, out, _stand_in(0.7, calls), max_probes=3)
    chain_run.run_chain(ch, log=lambda s: None)
    assert len(calls) == 3  # max_probes
    assert json.loads((out / "step~2.json").read_text())["status"] == "max_probes"
    ch, _ = _gamma_chain(user, out, _stand_in(0.7, calls), max_probes=10)
    last = chain_run.run_chain(ch, log=lambda s: None)
    assert len(calls) == 6 and json.loads(last.read_text())["status"] == "converged"
    assert calls[3] not in calls[:3]  # resumed: no probe repeated
    # other settings: the chain's probes and steps are gone, the search starts again
    messages = []
    ch, _ = _gamma_chain(user, out, _stand_in(0.7, calls), gamma_max=3.2, max_probes=2)
    chain_run.run_chain(ch, log=messages.append)
    assert "starting afresh" in messages[0]
    assert calls[-2] == 0.0 and sorted(p.name for p in out.iterdir()) == [
        "probe~0", "probe~1", "step~0.json", "step~1.json"]
