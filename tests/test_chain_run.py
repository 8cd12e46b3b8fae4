"""The chain machine serves both the h_stop and the Gamma chain (granflow.run.chain_run).

One run_chain, one step writer and reader, one probe-directory rule and one status
vocabulary for a step-down chain along N and a Fig. 1 chain along Gamma; the probes run
through one runner (:func:`granflow.run.chain_run.run_probe`), each with its own controller.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers import ROOT, resolve_config

from granflow.model import config as gconfig
from granflow.model import phase as gphase
from granflow.model import sweep
from granflow.model.scene import BEADS_PER_D3
from granflow.run import chain, chain_run, hstop, hstop_chain
from granflow.run import phase as rphase

H_STOP = 6.0   # N-based height (d) below which the stand-in layer arrests
GAMMA_A = 0.7  # Gamma above which the stand-in pile flows


def _outcome(flowing: bool, h: float) -> chain_run.ProbeOutcome:
    return chain_run.ProbeOutcome(verdict="flowing" if flowing else "arrested",
                                  t_arrest=None if flowing else 0.49, h_over_d=h,
                                  reason="stand-in", simulated_time=1.0, wall_seconds=1.0,
                                  cpu_seconds=1.0)


def layer(ch, scene, run_dir, source, log):
    run_dir.mkdir(parents=True)
    h = scene.n_particles / (BEADS_PER_D3 * scene.box.area_d2())
    return _outcome(h >= H_STOP, h - 0.9)


def pile(ch, scene, run_dir, source, log):
    run_dir.mkdir(parents=True)
    g = scene.vibration.gamma if scene.vibration.active else 0.0
    return _outcome(g >= GAMMA_A, 9.5)


@pytest.fixture
def config():
    return gconfig.load(ROOT / "config" / "config.yaml", overrides={"fidelity": "quick"})


def step_down(config, root, runner=layer):
    case = sweep.HStopCase(theta=24.0, gamma=0.0, lambda_over_d=3.0)
    n_min, n_max = sweep.hstop_range(config)
    settings = {**sweep.hstop_settings({"hstop": {**config["hstop"],
                                                  "protocol": "step_down"}}),
                "max_probes": 20}
    return hstop_chain.StepDownChain.of(root, scene_params=sweep.hstop_scene_params(config, case),
                                        n_min=n_min, n_max=n_max, settings=settings,
                                        runner=runner)


def gamma(root, runner=pile):
    user = gconfig.read_yaml(ROOT / "config" / "config.yaml")
    user["phase"] = {"theta_c": 21.5, "h_over_d": [10], "protocols": {"rest": [19], "flow": []},
                     "gamma_min": 0.05, "gamma_max": 6.4, "tolerance": 0.25, "seeds": [1]}
    cfg = resolve_config(user)
    return rphase.GammaChain.of(root, gphase.chain_config(cfg), gphase.chains(cfg)[0],
                                runner=runner)


def test_the_chain_machine_serves_both_the_h_stop_and_the_gamma_chain(config, tmp_path):
    chains = {"N": step_down(config, tmp_path / "hstop"), "Gamma": gamma(tmp_path / "phase")}
    for axis, ch in chains.items():
        last = chain_run.run_chain(ch, log=lambda s: None)
        step = chain_run.read_step(last)
        assert step.plan.axis.name == axis
        assert step.status == step.record["status"] == "converged"
        assert step.status in chain.STATUSES
        k = len(step.probes)
        # one step file per probe, one run directory per probe, both by the probe's index
        assert sorted(p.name for p in ch.root.iterdir()) == sorted(
            [f"step~{j}.json" for j in range(k)] + [f"probe~{j}" for j in range(k)])
        assert chain_run.last_step(ch.root) == last == chain_run.step_path(ch.root, k - 1)
        assert {"protocol", "plan", "settings", "probes", "status"} <= set(step.record)
        for j, p in enumerate(step.record["probes"]):
            assert p["run"] == str(chain_run.probe_dir(ch.root, j))
            assert set(p) == {step.plan.axis.key, "h_over_d", "h_nominal_over_d", "verdict",
                              "source", "t_arrest", "simulated_time", "wall_seconds",
                              "cpu_seconds", "bead_seconds", "run", "reason"}
        b = step.plan.bracket(step.probes)
        assert b.kind == "value"
        if axis == "N":
            lo, hi = b.arrested.h_nominal_over_d, b.flowing.h_nominal_over_d
            assert lo < H_STOP <= hi
        else:
            assert b.arrested.x < GAMMA_A <= b.flowing.x
        # a finished chain is not run again
        assert chain_run.run_chain(ch, log=lambda s: None) == last


def test_one_runner_runs_the_probes_of_both_chains(config, tmp_path, monkeypatch):
    """run_probe continues each probe from its source's last segment, cuts beads only when
    it has fewer, and asks the chain's own controller."""
    runs = []

    def fake_simulate(scene, run_dir, *, controller, restart_from=None, delete_above=None,
                      **kw):
        run_dir = Path(run_dir)
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "scene.json").write_text(json.dumps({"n_particles": scene.n_particles}))
        runs.append((run_dir.name, type(controller).__name__,
                     None if restart_from is None else Path(restart_from).name, delete_above))
        if isinstance(controller, hstop_chain.LayerController):
            h = scene.n_particles / (BEADS_PER_D3 * scene.box.area_d2())
            flowing, extra = h >= H_STOP, {"t_arrest": None if h >= H_STOP else 0.49}
        else:
            g = scene.vibration.gamma if scene.vibration.active else 0.0
            flowing, extra = g >= GAMMA_A, {}
        return {"verdict": {"flowing": flowing, "decided": True, "reason": "fake", **extra},
                "simulated_time": 1.0, "wall_seconds": 1.0}

    monkeypatch.setattr(chain_run, "simulate", fake_simulate)
    monkeypatch.setattr(chain_run, "last_segment", lambda d: (Path(d) / "last.restart",
                                                              Path(d) / "last.bin"))
    monkeypatch.setattr(chain_run, "cut_height", lambda dump, n: 0.01 * n)
    monkeypatch.setattr(chain_run, "probe_height_over_d", lambda scene, d, w: 9.5)
    hs = chain_run.read_step(chain_run.run_chain(step_down(config, tmp_path / "hstop",
                                                           chain_run.simulate_probe),
                                                 log=lambda s: None))
    ph = chain_run.read_step(chain_run.run_chain(gamma(tmp_path / "phase",
                                                       chain_run.simulate_probe),
                                                 log=lambda s: None))
    by_dir = {}
    for name, controller, restart, cut in runs:
        by_dir.setdefault(controller, []).append((name, restart, cut))
    assert set(by_dir) == {"LayerController", "ProbeController"}
    for step, controller in ((hs, "LayerController"), (ph, "ProbeController")):
        for (name, restart, cut), p in zip(by_dir[controller], step.probes):
            assert restart == (None if p.source is None else "last.restart")
            if p.source is not None and step.plan.axis is chain.N_AXIS:
                assert cut == pytest.approx(0.01 * p.x)  # cut from a larger layer
            else:
                assert cut is None  # a fresh pile, or Gamma changed at the same N
    assert hs.status == ph.status == "converged"


def test_a_step_down_probe_left_undecided_is_refused(config, tmp_path):
    def undecided(ch, scene, run_dir, source, log):
        run_dir.mkdir(parents=True)
        return chain_run.ProbeOutcome("undecided", None, 5.0, "still moving", 1.0, 1.0, 1.0)

    ch = step_down(config, tmp_path, undecided)
    with pytest.raises(chain.ChainError, match="stopped undecided"):
        ch.step(None, tmp_path / "step~0.json", lambda s: None)


def test_the_bisection_runs_on_the_same_run_chain(config, tmp_path, monkeypatch):
    """The bisection protocol keeps its own steps (probe~N directories, no settings) and is
    run by the same loop."""
    steps = []

    def fake_step(previous, output, **kw):
        status = "probing" if len(steps) < 2 else "converged"
        steps.append((previous, Path(output).name, kw["probe_root"]))
        chain_run.write_step(output, {"status": status, "probes": []})

    monkeypatch.setattr(hstop, "hstop_step", fake_step)
    ch = hstop_chain.chain_of("bisection", tmp_path, scene_params={}, n_min=10, n_max=100,
                              settings={**config["hstop"], "protocol": "bisection",
                                        "threshold": 0.01, "window": 0.49,
                                        "probe_time": 4.9, "max_probes": 8})
    last = chain_run.run_chain(ch, log=lambda s: None)
    assert [s[1] for s in steps] == ["step~0.json", "step~1.json", "step~2.json"]
    assert last == chain_run.step_path(tmp_path, 2) and steps[1][0] == tmp_path / "step~0.json"
    with pytest.raises(ValueError, match="allowed step_down, bisection"):
        hstop_chain.chain_of("guess", tmp_path, scene_params={}, n_min=1, n_max=2, settings={})


def test_the_workflow_step_runs_the_chain_of_its_protocol(config, tmp_path, monkeypatch):
    """hstop_chain.step, the hstop_step checkpoint's entry: step k + 1 continues the file of
    step k, as run_chain does."""
    monkeypatch.setattr(hstop_chain.StepDownChain, "__init__", _with_runner(layer))
    case = sweep.HStopCase(theta=24.0, gamma=0.0, lambda_over_d=3.0)
    n_min, n_max = sweep.hstop_range(config)
    kw = dict(protocol="step_down", scene_params=sweep.hstop_scene_params(config, case),
              n_min=n_min, n_max=n_max, root=tmp_path / "a",
              settings=sweep.hstop_settings({"hstop": {**config["hstop"],
                                                       "protocol": "step_down"}}),
              log=lambda s: None)
    previous = None
    for k in range(3):
        out = tmp_path / "a" / f"step~{k}.json"
        hstop_chain.step(previous, out, **kw)
        previous = out
    whole = chain_run.run_chain(step_down(config, tmp_path / "b"), log=lambda s: None)
    first = json.loads(whole.with_name("step~2.json").read_text())
    mine = json.loads(previous.read_text())
    assert [p["n"] for p in mine["probes"]] == [p["n"] for p in first["probes"]]


def _with_runner(runner):
    init = hstop_chain.StepDownChain.__init__

    def __init__(self, *args, **kw):
        kw["runner"] = runner
        init(self, *args, **kw)
    return __init__
