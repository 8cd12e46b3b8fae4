"""The cost model (granflow.model.cost) on a synthetic config: particle-step arithmetic, totals."""

import math

import pytest

from granflow.cli import main
from granflow.model import config as gconfig
from granflow.model import cost, phase, sweep


@pytest.fixture
def cfg(root):
    user = {
        "fidelity": "smoke",
        "box": {"lx_over_d": 8, "ly_over_d": 8},
        "timing": {"dt": 1.0e-4, "settle_time": 0.3, "tilt_time": 0.1, "segment_time": 0.245,
                   "max_time": 0.98, "average_time": 0.49, "launch_theta": 30.0,
                   "launch_time": 0.2},
        "steady": {"window": 0.245},
        "parallel": {"beads_per_rank": 3000, "max_ranks": 1},
        "grid": [{"id": "a", "regime": "gravity", "lambda_over_d": 3, "theta": 24,
                  "N": [12500, 25000], "gamma": [0]}],
        "rows": "all",
        "hstop": {"grid": [{"id": "h", "lambda_over_d": 3, "theta": [28], "gamma": [0]}],
                  "rows": "all", "h_max_over_d": 8, "h_min_over_d": 1.5,
                  "tolerance_over_d": 1.0, "max_probes": 6, "probe_time": 0.98,
                  "window": 0.245},
    }
    return gconfig.resolve(user, root / "config" / "presets")


def test_simulate_particle_steps_are_n_times_settle_tilt_and_flow_steps(cfg):
    est = cost.estimate(cfg, "upper", throughput=1.0e6)
    points = sweep.points(cfg)
    assert [p.n for p in points] == [400, 800]
    sc = sweep.scene(cfg, points[0])
    period = sc.steps_per_period  # 248 steps at dt ~ 1e-4
    assert period == 248
    # settle 13 periods, tilt up 5, launch hold at 30 deg 9, tilt down 5
    settle = sc.steps(0.3) + sc.steps(0.1) + sc.steps(0.2) + sc.steps(0.1)
    assert settle == sc.preparation_steps() == 32 * period
    seg = sc.steps(0.245)  # 10 periods
    flow = (4 + 2) * seg  # upper: max_time 0.98 s = 4 segments, average 0.49 s = 2
    expected = (400 + 800) * (settle + flow)
    assert est.rules["simulate"].particle_steps == pytest.approx(expected)
    lower = cost.estimate(cfg, "lower", throughput=1.0e6)
    flow_lower = (2 + 2) * seg  # two steady windows of 0.245 s, then the average
    assert lower.rules["simulate"].particle_steps == pytest.approx(1200 * (settle + flow_lower))


def test_wall_and_core_seconds_add_up_per_rule_and_in_total(cfg):
    est = cost.estimate(cfg, "upper", throughput=1.0e6)
    sim = est.rules["simulate"]
    # 1200 beads x (32 + 6 x 10 periods of 248 steps) = 27.3792e6 particle steps at 1e6/s
    # (at the scene's step, a whole fraction of the period just under DT_REF_S), 2 jobs x 7
    # LIGGGHTS starts (settle and 6 segments), 2 job overheads
    factor = cost.step_factor(sweep.scene(cfg, sweep.points(cfg)[0]).dt)
    assert 0.98 < factor < 1.0
    expected_wall = (27.3792 * factor + 2 * 7 * cost.LIGGGHTS_START_S
                     + 2 * cost.JOB_OVERHEAD_S)
    assert sim.jobs == 2
    assert sim.wall_seconds == pytest.approx(expected_wall)
    assert sim.core_seconds == pytest.approx(expected_wall)  # one rank each
    total = sum(r.core_seconds for r in est.rules.values())
    assert est.core_seconds == pytest.approx(total)
    rows = {r["rule"]: r for r in est.as_rows()}
    assert rows["total"]["core_hours"] == pytest.approx(total / 3600)
    assert rows["total"]["jobs"] == sum(r.jobs for r in est.rules.values())
    assert est.wall_seconds(2) >= est.core_seconds / 2


def test_hstop_probes_follow_the_bisection(cfg):
    cfg = {**cfg, "hstop": {**cfg["hstop"], "protocol": "bisection"}}
    n_min, n_max = sweep.hstop_range(cfg)
    probes = cost.hstop_probes(cfg)
    # width 6.5 d, tolerance 1 d: 2 + ceil(log2(6.5 / 2)) = 4 probes
    assert probes == [n_max, n_min, (n_min + n_max) // 2, (n_min + n_max) // 2]
    est = cost.estimate(cfg, "upper", throughput=1.0e6)
    hs = est.rules["hstop_step"]
    assert hs.jobs == 4
    sc = sweep.hstop_scene(cfg, sweep.hstop_cases(cfg)[0], n_max)
    settle = sc.preparation_steps()
    probe = 4 * sc.steps(0.245)
    assert hs.particle_steps == pytest.approx(n_max * settle + sum(probes) * probe)
    assert est.rules["hstop_summary"].jobs == 1 and est.rules["collect_hstop"].jobs == 1


def test_step_down_chains_priced_from_their_protocol(cfg):
    """lower: the lowest probe flows at once (one fresh pile, observation_time); upper: the
    launched piles climb to n_max one segment each, then that pile's observation_time and
    cuts of coarse_fraction down to n_min, then one step up and one down."""
    hs = cfg["hstop"]
    assert hs["protocol"] == "step_down"
    n_min, n_max = sweep.hstop_range(cfg)
    t_obs, seg = hs["observation_time"], cfg["timing"]["segment_time"]
    assert cost.stepdown_probes(cfg, "lower") == [(n_min, True, t_obs)]
    up = cost.stepdown_probes(cfg, "upper")
    climb = [p for p in up if p[1]]
    assert climb[0] == (n_min, True, seg) and climb[-1] == (n_max, True, t_obs)
    assert all(a[0] < b[0] for a, b in zip(climb, climb[1:]))
    cuts = up[len(climb):]
    assert all(not fresh for _, fresh, _ in cuts) and len(up) <= hs["max_probes"]
    lower = cost.estimate(cfg, "lower", throughput=1.0e6).rules["hstop_step"]
    sc = sweep.hstop_scene(cfg, sweep.hstop_cases(cfg)[0], n_min)
    steps = sc.preparation_steps() + cost.segments_for(t_obs, sc) * sc.steps(seg)
    assert lower.jobs == 1 and lower.particle_steps == pytest.approx(n_min * steps)


def test_two_ranks_cost_more_core_seconds_but_less_wall(cfg):
    one = cost.run_wall(1e8, 1, 0, 1e6)
    two = cost.run_wall(1e8, 2, 0, 1e6)
    assert two < one < 2 * two
    assert cost.speedup(2) == pytest.approx(cost.SPEEDUP_2RANKS)
    assert math.isclose(cost.speedup(1), 1.0)


def test_bad_bound_is_refused(cfg):
    with pytest.raises(ValueError, match="bound"):
        cost.estimate(cfg, "median")


def test_estimate_command_prints_every_rule(root, capsys):
    code = main(["estimate", str(root / "config" / "config.yaml"),
                 "--config-override", "fidelity=smoke", "--config-override",
                 "timing.max_time=0.49"])
    out = capsys.readouterr().out
    assert code == 0
    for word in ("simulate", "reduce_profiles", "hstop_step", "total", "fidelity smoke"):
        assert word in out


def test_disk_model_counts_kept_dumps_and_restarts():
    """One scene: the dumps of its averaging segments and its last restart are what is left;
    its largest footprint is every segment's dumps before the pruning."""
    from helpers import ROOT
    cfg = gconfig.load(ROOT / "config" / "config.yaml")
    est = cost.estimate(cfg, "upper", throughput=1.0e6)
    point = sweep.points(cfg)[0]
    sc = sweep.scene(cfg, point)
    transient, average = cost.flow_segments(sc, cfg, "upper")
    per_seg = cost.dump_bytes(sc, 1)
    steps = sc.steps(sc.timing.segment_time)
    assert per_seg == pytest.approx(sc.n_particles * (
        steps // sc.sample_every * cost.ATOM_BYTES
        + steps // sc.contact_sample_every * cost.CONTACT_BYTES))
    kept = est.disk.per_job[sweep.scene_runs(cfg)[0].name]  # the point's first seed's run
    assert kept > average * per_seg and kept < (average + 1) * per_seg
    assert est.disk.peak_run >= (transient + average) * per_seg
    assert est.disk.kept == pytest.approx(sum(est.disk.per_job.values()))


def test_estimate_of_what_is_left(tmp_path):
    """Finished scene runs and h_stop chains in the results folder are not counted again."""
    from helpers import ROOT
    cfg = gconfig.load(ROOT / "config" / "config.yaml")
    runs = ({r.name: r for r in sweep.scene_runs(cfg, cfg)},
            {r.name: r for r in sweep.hstop_runs(cfg, cfg)})
    full = cost.estimate(cfg, "upper", results=tmp_path, runs=runs)
    scene, chain = next(iter(runs[0])), next(iter(runs[1]))
    assert scene == "theta~24/N~12500/gamma~0/dl~0.333/seed~1"
    for f in (f"scenes/{scene}/run/manifest.json", f"benchmarks/simulate/{scene}.tsv",
              f"hstop/{chain}/step~0.json", f"hstop/{chain}/hstop.json",
              f"benchmarks/hstop_step/{chain}/step~0.tsv"):
        (tmp_path / f).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / f).write_text("{}")
    left = cost.estimate(cfg, "upper", results=tmp_path, runs=runs)
    assert left.rules["simulate"].jobs == full.rules["simulate"].jobs - 1
    assert left.rules["hstop_summary"].jobs == full.rules["hstop_summary"].jobs - 1
    assert scene not in left.rules["simulate"].per_job
    assert len(runs[0]) == len(sweep.points(cfg)) * len(sweep.seeds(cfg))  # once per seed


def test_expected_cost_lies_between_the_bounds_by_the_measured_fractions(root):
    cfg = gconfig.load(root / "config" / "config.yaml", overrides={"seeds": [1]})
    lo, up = cost.estimate(cfg, "lower"), cost.estimate(cfg, "upper")
    ex = cost.expected(lo, up)
    plo, pup = cost.phase_estimate(cfg, "lower"), cost.phase_estimate(cfg, "upper")
    pex = cost.expected(plo, pup)
    for rule, f in cost.BETWEEN_BOUNDS.items():
        (a, b), got = ((plo.rules[rule].core_seconds, pup.rules[rule].core_seconds),
                       pex.rules[rule]) if rule == "phase_chain" else (
            (lo.rules[rule].core_seconds, up.rules[rule].core_seconds), ex.rules[rule])
        assert got.core_seconds == pytest.approx(a + f * (b - a))
        assert a < b or rule == "reduce_profiles", rule  # its rows are the same at both
    chains = {cost.chain_of(j) for j in up.rules["hstop_step"].per_job}
    assert set(ex.rules["hstop_step"].per_job) == chains
    assert sum(ex.rules["hstop_step"].per_job.values()) == pytest.approx(
        ex.rules["hstop_step"].core_seconds)


def test_the_rest_of_a_chain_from_its_next_step():
    probes = [10.0, 20.0, 30.0]
    assert cost.remaining(probes, 0) == 60.0 and cost.remaining(probes, 2) == 30.0
    assert cost.remaining(probes, 5) == 30.0  # longer than planned: one more probe
    assert cost.remaining([], 0) == 0.0


def test_jobs_without_liggghts_cost_their_measured_seconds():
    assert cost.fixed_seconds("fit_laws") == cost.FIXED_JOB_S["fit_laws"] > 1.0
    assert cost.fixed_seconds("ablation_table") == cost.FIXED_DEFAULT_S

def _stored_jobs():
    import json
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "benchmarks"))
    import calibrate_cost

    data = json.loads((root / "reference" / "speed" / "cost-jobs.json").read_text())
    return calibrate_cost, data


def test_the_machine_constants_are_the_fit_of_the_stored_jobs():
    """THROUGHPUT_1RANK, DT_SHARE, LIGGGHTS_START_S, JOB_OVERHEAD_S and RUN_RATIO_BAND are
    what benchmarks/calibrate_cost.py fits to bed 1's LIGGGHTS jobs of the default run and
    the convergence study's runs (reference/speed/cost-jobs.json), to the digits the code
    keeps; REDUCE_* are the fit of the default run's reduce jobs; FIXED_JOB_S are the means
    of that run's jobs without LIGGGHTS, FIXED_JOB_RANGE_S their range over it and the
    small studies."""
    calibrate_cost, data = _stored_jobs()
    jobs = data["jobs"] + data["dt_runs"]
    f = calibrate_cost.fit(jobs, seed=1)
    assert cost.THROUGHPUT_1RANK == pytest.approx(f.throughput, rel=0.01)
    assert cost.DT_SHARE == pytest.approx(f.dt_share, abs=0.01)
    assert cost.LIGGGHTS_START_S == pytest.approx(f.start_s, abs=0.01)
    assert cost.JOB_OVERHEAD_S == pytest.approx(f.job_s, abs=0.01)
    band = calibrate_cost.ratio_band(jobs, f, seed=1)
    assert cost.RUN_RATIO_BAND == pytest.approx(band, abs=0.01)
    job_s, rate = calibrate_cost.fit_reduce(data["reduce"])
    assert cost.REDUCE_JOB_S == pytest.approx(job_s, abs=0.01)
    assert cost.REDUCE_ROWS_PER_S == pytest.approx(rate, rel=0.01)
    assert set(data["fixed"]) == set(cost.FIXED_JOB_S) == set(cost.FIXED_JOB_RANGE_S)
    for rule, walls in data["fixed"].items():
        assert cost.FIXED_JOB_S[rule] == pytest.approx(sum(walls) / len(walls), abs=0.05)
    for rule, (lo, up) in calibrate_cost.fixed_range(data).items():
        assert cost.FIXED_JOB_RANGE_S[rule] == pytest.approx((lo, up), abs=0.01)
        assert lo <= cost.FIXED_JOB_S[rule] <= up


def test_the_phase_chains_fraction_is_the_stored_runs_and_each_lies_in_its_bounds(root):
    """BETWEEN_BOUNDS["phase_chain"] is where the stored `snakemake phase` run's 20 chains
    lay between their bounds, and every one of them lay inside its own (the lower bound is
    one segment a probe: an arrest is called after half a window)."""
    calibrate_cost, data = _stored_jobs()
    cfg = gconfig.load(root / "config" / "config.yaml")
    f, inside = calibrate_cost.phase_fraction(data["phase"], cfg)
    assert len(data["phase"]) == len(phase.chains(cfg)) == inside == 20
    assert cost.BETWEEN_BOUNDS["phase_chain"] == pytest.approx(f, abs=0.01)


def test_a_smaller_step_costs_less_per_step_as_the_study_runs_measured():
    """The convergence study's runs at 2e-5 s cost 0.4-0.6 of a step at 1e-4 s (their walls
    over particle-steps), and the model's step factor says so; a larger step costs as
    DT_REF_S does."""
    _, data = _stored_jobs()
    def per_ps(dt_name):
        runs = [r for r in data["dt_runs"] if r["name"].endswith(f"_dt~{dt_name}_base~8")]
        assert len(runs) == 2  # the gravity and the vibration run
        return sum(r["wall"] / r["ps"] for r in runs) / 2, runs[0]["dt"]

    (ref, _), (small, dt) = per_ps("1e-4"), per_ps("2e-5")
    assert 0.4 < small / ref < 0.7
    assert cost.step_factor(dt) == pytest.approx(small / ref, abs=0.15)
    assert cost.step_factor(cost.DT_REF_S) == 1.0 == cost.step_factor(4e-4)
    assert cost.step_factor(0.0) == pytest.approx(1.0 - cost.DT_SHARE)
    one = cost.run_wall(1e8, 1, 0, 1e6, dt=cost.DT_REF_S / 2)
    assert one == pytest.approx(100.0 * cost.step_factor(cost.DT_REF_S / 2)
                                + cost.JOB_OVERHEAD_S)
