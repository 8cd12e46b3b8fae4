"""The paper's h_stop protocol on the chain machine (granflow.run.chain.StepPlan,
granflow.run.hstop_chain.StepDownChain, granflow.run.chain_run), on known answers: a stand-in
pile whose arrest time follows a known law, the mobility of beads on a periodic base, the
chain's ends, its resumption after a kill, and its config refusals."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT, resolve_config

from granflow.model import config as gconfig
from granflow.model import sweep
from granflow.model.scene import BEADS_PER_D3
from granflow.run import chain, chain_run, hstop_chain

D = 0.006
SEGMENT = 0.49


# ---- the mobility of the layer ---------------------------------------------------------------
def test_mobility_follows_beads_across_the_periodic_boundary():
    lx = ly = 10 * D
    ids = [np.array([1, 2, 3, 4])] * 3
    still = np.array([[0.5 * lx, 0.5 * ly, D]])
    # bead 1 crosses x = lx in two steps of 0.3 d (0.6 d in all: mobile); bead 2 rattles by
    # 0.04 d and comes back; bead 3 creeps 0.05 d (below 0.1 d); bead 4 does not move
    p0 = np.array([[lx - 0.1 * D, 0.2 * ly, D], [0.3 * lx, 0.3 * ly, D],
                   [0.6 * lx, 0.6 * ly, D], still[0]])
    p1 = p0 + np.array([[0.3 * D, 0, 0], [0.04 * D, 0, 0], [0.025 * D, 0, 0], [0, 0, 0]])
    p1[0, 0] -= lx  # wrapped into the box
    p2 = p1 + np.array([[0.3 * D, 0, 0], [-0.04 * D, 0, 0], [0.025 * D, 0, 0], [0, 0, 0]])
    # the rows come in another order in each snapshot (the dump is not sorted)
    order = np.array([2, 0, 3, 1])
    m = chain.layer_mobility(np.array([0.0, 0.1, 0.2]), [ids[0], ids[1][order], ids[2]],
                                [p0, p1[order], p2], box_lengths=(lx, ly), d=D,
                                mobile_over_d=0.1)
    assert m.fraction == pytest.approx(0.25)
    assert m.mean_dx_over_d == pytest.approx((0.6 + 0.0 + 0.05 + 0.0) / 4)


def test_beads_rattling_across_the_slope_are_no_bulk_motion():
    """A vibrated base: 40 % of the beads wander 0.3 d across the slope (y) and back down it
    by 0.05 d, the rest stay: mobile by the fraction, no bulk motion down the slope."""
    rng = np.random.default_rng(1)
    n = 100
    ids = np.arange(1, n + 1)
    p0 = rng.uniform(0, 10 * D, (n, 3))
    p1 = p0.copy()
    p1[:40, 1] += 0.3 * D
    p1[:40, 0] -= 0.05 * D
    m = chain.layer_mobility(np.array([0.0, 0.49]), [ids, ids], [p0, p1],
                                box_lengths=(10 * D, 10 * D), d=D, mobile_over_d=0.1)
    assert m.fraction == pytest.approx(0.4)
    v = chain.layer_verdict([0.49], [m], observation_time=4.9, mobile_fraction_max=0.05,
                               mobile_over_d=0.1)
    assert (v.decided, v.verdict) == (True, "arrested") and "down the slope" in v.reason


def test_mobility_refuses_snapshots_of_different_beads():
    p = np.zeros((2, 3))
    with pytest.raises(ValueError, match="different beads"):
        chain.layer_mobility(np.array([0.0, 1.0]), [np.array([1, 2]), np.array([1, 3])],
                                [p, p], box_lengths=(1.0, 1.0), d=D, mobile_over_d=0.1)


def _flow(fraction, dx=5.0):
    return chain.Mobility(fraction, dx)


def test_layer_verdict_calls_arrest_at_once_and_flowing_only_after_the_observation_time():
    kw = dict(observation_time=4.9, mobile_fraction_max=0.05, mobile_over_d=0.1)
    v = chain.layer_verdict([0.49, 0.98], [_flow(0.6), _flow(0.01)], **kw)
    assert (v.decided, v.verdict, v.t_arrest) == (True, "arrested", 0.98)
    ends = [SEGMENT * k for k in range(1, 10)]  # 4.41 s: one window short of T_obs
    v = chain.layer_verdict(ends, [_flow(0.3)] * 9, **kw)
    assert not v.decided
    v = chain.layer_verdict(ends + [4.9], [_flow(0.3)] * 10, **kw)
    assert (v.decided, v.verdict) == (True, "flowing")
    # a creep of 0.05 d per window with 30 % of the beads mobile: no bulk motion
    v = chain.layer_verdict([0.49], [_flow(0.3, dx=0.05)], **kw)
    assert (v.decided, v.verdict) == (True, "arrested")


# ---- the chain's ends ------------------------------------------------------------------------
def _probe(n, verdict, source=None):
    return chain.Probe(x=n, h_over_d=n / 100, h_nominal_over_d=n / 100, verdict=verdict,
                       source=source)


def test_the_entry_gallops_up_while_launched_piles_arrest_and_bounds_nothing():
    plan = chain.StepPlan(n_entry=200, n_min=150, n_max=1000, step_n=50,
                          tolerance_over_d=0.25)
    probes = [_probe(200, "arrested"), _probe(250, "arrested")]
    assert plan.next_probe(probes) == chain.NextProbe(350, None)
    probes += [_probe(350, "flowing")]  # 350 flows; 200 and 250 were launched: no bound
    nxt = plan.next_probe(probes)
    assert nxt.source == 2 and nxt.x == 350 - max(50, round(0.25 * 350))
    assert plan.bracket(probes).kind == "pending"


def test_a_chain_ends_no_entry_upper_bound_or_converged():
    plan = chain.StepPlan(n_entry=900, n_min=150, n_max=1000, step_n=50,
                          tolerance_over_d=0.25)
    no_entry = [_probe(900, "arrested"), _probe(1000, "arrested")]
    assert plan.status(no_entry) == "no_entry"
    assert plan.bracket(no_entry).kind == "no_entry"
    assert math.isnan(plan.bracket(no_entry).estimate(lambda p: p.h_over_d)[0])
    below = [_probe(150, "flowing")]
    assert replace(plan, n_entry=150).status(below) == "below_range"
    assert replace(plan, n_entry=150).bracket(below).kind == "upper_bound"
    done = [_probe(900, "flowing"), _probe(675, "arrested", 0), _probe(850, "flowing", 0),
            _probe(800, "arrested", 2)]
    assert plan.status(done) == "converged"
    b = plan.bracket(done)
    assert b.estimate(lambda p: p.h_nominal_over_d) == (8.25, 0.25)


def replace(plan, **kw):
    import dataclasses
    return dataclasses.replace(plan, **kw)


# ---- a stand-in pile with a known law of arrest ---------------------------------------------
H_TRUE = 6.0      # N-based height (d) below which a layer arrests, given time enough
TAU_A = 0.5       # s d: a layer h below H_TRUE arrests after TAU_A / (H_TRUE - h)
H_START = 8.0     # a pile launched from rest flows only above this height
OFFSET = 0.9      # the measured free surface lies this far below the N-based height


class StandIn:
    """The chain's runner for a pile that obeys the law above, judged by the protocol's own
    verdict."""

    def __init__(self, observation_time: float, fail_at: int | None = None):
        self.t_obs = observation_time
        self.fail_at = fail_at
        self.calls: list[tuple[int, str, float]] = []

    def __call__(self, ch, scene, run_dir, source, log):
        settings = ch.settings
        k = int(run_dir.name.split("~")[1])
        if self.fail_at == k:
            self.fail_at = None
            raise KeyboardInterrupt("killed mid-step")
        h = scene.n_particles / (BEADS_PER_D3 * scene.box.area_d2())
        if source is None and h < H_START:
            t_a = SEGMENT
        else:
            t_a = math.inf if h >= H_TRUE else TAU_A / (H_TRUE - h)
        ends, mobility = [], []
        while True:
            t = SEGMENT * (len(ends) + 1)
            ends.append(t)
            mobility.append(_flow(0.0, 0.0) if t >= t_a else _flow(0.4))
            v = chain.layer_verdict(ends, mobility, observation_time=self.t_obs,
                                       mobile_fraction_max=settings["mobile_fraction"],
                                       mobile_over_d=settings["mobile_over_d"])
            if v.decided:
                break
        self.calls.append((k, v.verdict, ends[-1]))
        return chain_run.ProbeOutcome(verdict=v.verdict, t_arrest=v.t_arrest,
                                      h_over_d=h - OFFSET, reason=v.reason,
                                      simulated_time=ends[-1], wall_seconds=1.0,
                                      cpu_seconds=1.0)


@pytest.fixture
def quick():
    config = gconfig.load(ROOT / "config" / "config.yaml", overrides={"fidelity": "quick"})
    case = sweep.HStopCase(theta=24.0, gamma=0.0, lambda_over_d=3.0)
    return config, dict(sweep.hstop_scene_params(config, case)), sweep.hstop_range(config)


def _chain(root, params, n_range, settings, pile):
    return hstop_chain.StepDownChain.of(root, scene_params=params, n_min=n_range[0],
                                        n_max=n_range[1], settings=settings, runner=pile)


def _summary(last):
    return hstop_chain.summary(last, theta=24.0, gamma=0.0, lambda_over_d=3.0,
                               tolerance_over_d=0.125)


def _settings(config, t_obs):
    return {**sweep.hstop_settings({"hstop": {**config["hstop"], "protocol": "step_down"}}),
            "observation_time": t_obs, "max_probes": 20, "entry_margin_over_d": 1.0}


@pytest.mark.parametrize("t_obs", [2.45, 9.8])
def test_the_chain_finds_the_stand_in_h_stop_within_its_step(quick, tmp_path, t_obs):
    config, params, (n_min, n_max) = quick
    pile = StandIn(t_obs)
    settings = _settings(config, t_obs)
    last = chain_run.run_chain(_chain(tmp_path, params, (n_min, n_max), settings, pile),
                               log=lambda s: None)
    s = _summary(last)
    # what a finite T_obs can see: the layer whose arrest takes exactly T_obs
    h_seen = H_TRUE - TAU_A / t_obs
    lo = s["h_stop_nominal_over_d"] - s["half_width_nominal_over_d"]
    hi = s["h_stop_nominal_over_d"] + s["half_width_nominal_over_d"]
    step = settings["step_over_d"]
    assert s["status"] == "converged" and s["kind"] == "value"
    assert lo <= h_seen < hi
    assert hi - lo <= step + 2 / (BEADS_PER_D3 * 100)
    # the measured height is the same bracket, OFFSET lower
    assert s["h_stop_over_d"] == pytest.approx(s["h_stop_nominal_over_d"] - OFFSET)
    # never flowing before T_obs; arrests called at the first window that shows them
    assert all(t >= t_obs - 1e-9 for _, verdict, t in pile.calls if verdict == "flowing")
    assert any(verdict == "arrested" and t < t_obs for _, verdict, t in pile.calls)
    # the closing arrest is cut from the smallest flowing probe, by at most one step
    rec = json.loads(Path(last).read_text())
    flows = [p for p in rec["probes"] if p["verdict"] == "flowing"]
    f = min(range(len(rec["probes"])), key=lambda i: (rec["probes"][i]["verdict"] != "flowing",
                                                      rec["probes"][i]["n"]))
    closing = [p for p in rec["probes"] if p["verdict"] == "arrested" and p["source"] == f]
    assert flows and closing
    assert rec["probes"][f]["h_nominal_over_d"] - max(p["h_nominal_over_d"] for p in closing) \
        <= step + 1e-6


def test_a_longer_observation_time_finds_a_higher_h_stop_on_the_stand_in(quick, tmp_path):
    config, params, (n_min, n_max) = quick
    found = []
    for t_obs in (1.47, 11.76):
        last = chain_run.run_chain(_chain(tmp_path / f"t{t_obs}", params, (n_min, n_max),
                                          _settings(config, t_obs), StandIn(t_obs)),
                                   log=lambda s: None)
        found.append(_summary(last)["h_stop_nominal_over_d"])
    # TAU_A / T_obs: 0.34 d and 0.04 d below H_TRUE
    assert found[0] < found[1] <= H_TRUE + 0.5


def test_a_chain_killed_mid_step_resumes_to_the_same_bytes(quick, tmp_path):
    config, params, (n_min, n_max) = quick
    settings = _settings(config, 4.9)

    def run(pile):
        return chain_run.run_chain(_chain(tmp_path / "chain", params, (n_min, n_max),
                                          settings, pile), log=lambda s: None)

    last = run(StandIn(4.9))
    whole = {p.name: p.read_bytes() for p in sorted((tmp_path / "chain").glob("step~*"))}
    for p in (tmp_path / "chain").glob("step~*"):
        p.unlink()
    with pytest.raises(KeyboardInterrupt):
        run(StandIn(4.9, fail_at=3))
    assert sorted(p.name for p in (tmp_path / "chain").glob("step~*")) == \
        ["step~0.json", "step~1.json", "step~2.json"]
    assert run(StandIn(4.9)) == last
    again = {p.name: p.read_bytes() for p in sorted((tmp_path / "chain").glob("step~*"))}
    assert again == whole


# ---- config refusals -------------------------------------------------------------------------
@pytest.fixture
def user():
    return gconfig.read_yaml(ROOT / "config" / "config.yaml")


@pytest.mark.parametrize("key, value, message", [
    ("observation_time", 0, r"'hstop.observation_time' = 0: must be > 0"),
    ("observation_time", 1000, r"'hstop.observation_time' = 1000: must be <= 600"),
    ("observation_time", 0.1, r"'hstop.observation_time' = 0.1: must be at least one segment"),
    ("step_over_d", 0, r"'hstop.step_over_d' = 0: must be > 0"),
    ("step_over_d", 6, r"'hstop.step_over_d' = 6: must be <= 5"),
    ("coarse_fraction", 0.7, r"'hstop.coarse_fraction' = 0.7: must be <= 0.5"),
    ("coarse_fraction", -0.1, r"'hstop.coarse_fraction' = -0.1: must be >= 0"),
    ("entry_margin_over_d", -1, r"'hstop.entry_margin_over_d' = -1: must be >= 0"),
    ("mobile_over_d", 0, r"'hstop.mobile_over_d' = 0: must be > 0"),
    ("mobile_over_d", 2, r"'hstop.mobile_over_d' = 2: must be <= 1"),
    ("mobile_fraction", 0.9, r"'hstop.mobile_fraction' = 0.9: must be <= 0.5"),
    ("mobile_fraction", 0, r"'hstop.mobile_fraction' = 0: must be > 0"),
    ("protocol", "guess", r"'hstop.protocol' = 'guess'"),
])
def test_step_down_keys_refused_naming_key_value_and_range(user, key, value, message):
    bad = copy.deepcopy(user)
    bad.setdefault("hstop", {})[key] = value
    with pytest.raises(gconfig.ConfigError, match=message):
        resolve_config(bad)


def test_each_protocol_reads_only_its_own_keys():
    base = {"hstop": {"protocol": "step_down", "observation_time": 9.8, "window": 0.49,
                      **{k: 1 for k in sweep.HSTOP_SETTINGS["step_down"]}}}
    base["hstop"]["observation_time"] = 9.8
    assert "window" not in sweep.hstop_settings(base)
    assert sweep.hstop_settings(base)["observation_time"] == 9.8
    bis = {"hstop": {**base["hstop"], "protocol": "bisection", "threshold": 0.01,
                     "probe_time": 4.9}}
    assert "observation_time" not in sweep.hstop_settings(bis)


def test_a_step_parses_its_chain_spec_once(quick, tmp_path, monkeypatch):
    """One Scene.from_dict per step: the spec is parsed once, every probe's Scene is a
    replacement of it (beads, ranks, time limit)."""
    from granflow.model.scene import Scene

    config, params, (n_min, n_max) = quick
    calls = []
    real = Scene.from_dict.__func__

    def counted(cls, data):
        calls.append(1)
        return real(cls, data)

    monkeypatch.setattr(Scene, "from_dict", classmethod(counted))
    settings = _settings(config, 4.9)
    _chain(tmp_path, params, (n_min, n_max), settings, StandIn(4.9)).step(
        None, tmp_path / "step~0.json", lambda s: None)
    assert len(calls) == 1
    spec = hstop_chain.ChainSpec.of(params, n_min, n_max)
    probe = spec.probe(500, settings, mpi_ranks=2)
    assert (probe.n_particles, probe.mpi_ranks) == (500, 2)
    assert probe.timing.max_time == pytest.approx(4.9 + probe.timing.segment_time)
    assert probe.timing.launch_theta == 0.0 and not probe.launched
