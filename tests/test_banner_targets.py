"""The cost banner prices the jobs Snakemake plans for the targets asked.

For every shipped target (a dry run of a small study), the banner's job counts are
Snakemake's own job-count table, rule by rule, and the banner is printed once. The pricing
itself (granflow.present.plan_price) is checked on planned jobs made by hand: a checkpoint
chain's step carries the rest of its chain, a nested ladder study is priced from its rung's
own config, jobs without LIGGGHTS at their measured seconds, a target at nothing.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from granflow.model import config as gconfig
from granflow.model import cost, sweep
from granflow.present import banner, plan_price
from granflow.present.plan_price import PlannedJob, Study

SNAKEMAKE = [sys.executable, "-m", "snakemake"]
SMOKE = ["fidelity=smoke", "study=bt"]
LADDER = "ladder={rungs: [quick, hstop-base20x100], seeds: [1]}"
SMOKE_VARIANTS = ("ablation={variants: [{id: floor_still, floor: still}, "
                  "{id: coverage_0.35, coverage: 0.35, parts: [flowrule]}]}")


def smk(root: Path, workdir: Path, *args: str) -> str:
    cmd = SNAKEMAKE + ["-s", str(root / "Snakefile"), "-d", str(workdir), "-n", "--cores", "2",
                       "--quiet", "rules", *args]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=workdir,
                         check=False)
    text = out.stdout + out.stderr
    assert out.returncode == 0 and "Traceback" not in text, text[-3000:]
    return text


def job_counts(text: str) -> dict[str, int]:
    """The 'Job stats' table of a Snakemake dry run: rule -> jobs."""
    out = {}
    for line in text.split("Job stats:")[1].splitlines()[3:]:
        m = re.fullmatch(r"(\w+)\s+(\d+)", line.strip())
        if not m:
            break
        out[m.group(1)] = int(m.group(2))
    return out


def banner_rows(text: str) -> dict[str, list[float]]:
    """The banner's table: rule -> [jobs, lower, expected, upper] (core time in its unit)."""
    assert text.count("granflow estimate of the jobs Snakemake plans") == 1, text[-3000:]
    table = text.split("granflow estimate of the jobs Snakemake plans")[1]
    out = {}
    for m in re.finditer(r"^\| (\w+) \| (\d+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|$", table,
                         re.MULTILINE):
        out[m.group(1)] = [float(v) for v in m.groups()[1:]]
        if m.group(1) == "total":
            break
    return out


def smoke(root: Path, **overrides) -> dict:
    return gconfig.load(root / "config" / "config.yaml",
                        overrides={"fidelity": "smoke", "study": "bt", **overrides})


def reference(root: Path) -> dict:
    return gconfig.load(root / "config" / "config.yaml")


def _single_file(root: Path) -> list[str]:
    run = sweep.scene_runs(smoke(root), reference(root))[0]
    return ["--config", *SMOKE, "--", f"results/study~bt/scenes/{run.name}/profiles.nc"]


TARGETS = {
    "all": lambda root: ["--config", *SMOKE],
    "scenes": lambda root: ["--config", *SMOKE, "--", "scenes"],
    "hstop": lambda root: ["--config", *SMOKE, "--", "hstop"],
    "phase": lambda root: ["--config", "study=bt", "seeds=[1]", "--", "phase"],
    "ladder": lambda root: ["--config", *SMOKE, LADDER, "--", "ladder"],
    "ablation": lambda root: ["--config", "study=bt", "seeds=[1]", "--", "ablation"],
    # a grid without the ablation's rows: its default variant runs them itself (the variants
    # whose bed the 8d base can hold: coverage 0.5 is refused there, test_ablation.py)
    "ablation at smoke": lambda root: ["--config", *SMOKE, SMOKE_VARIANTS, "--", "ablation"],
    "convergence": lambda root: ["--config", *SMOKE, "--", "convergence"],
    "a single file": _single_file,
    "own study": lambda root: ["--configfile", str(root / "tests" / "data" / "tiny_config.yaml"),
                               "--config", "study=own"],
}


@pytest.mark.parametrize("target", list(TARGETS))
def test_the_banner_counts_the_jobs_snakemake_plans_for_each_target(root, tmp_path, target):
    text = smk(root, tmp_path, *TARGETS[target](root))
    jobs, rows = job_counts(text), banner_rows(text)
    total, n = rows.pop("total"), jobs.pop("total")
    assert {rule: int(r[0]) for rule, r in rows.items()} == jobs and total[0] == n
    assert 0 < total[1] <= total[2] <= total[3], rows
    assert re.search(r"^\| wall on 2 cores \| \| .+ \| .+ \| .+ \|$", text, re.MULTILINE)


def test_a_single_file_is_priced_as_its_scene_run(root, tmp_path):
    text = smk(root, tmp_path, *_single_file(root))
    rows = banner_rows(text)
    assert set(rows) == {"simulate", "reduce_profiles", "total"}
    cfg = smoke(root)
    run = sweep.scene_runs(cfg, reference(root))[0]
    lo, up = (cost.estimate(cfg, b, runs=({run.name: run}, {})) for b in ("lower", "upper"))
    unit = 3600 if "(core-h)" in text else 60
    assert rows["total"][1] == pytest.approx(lo.core_seconds / unit, abs=0.006)
    assert rows["total"][3] == pytest.approx(up.core_seconds / unit, abs=0.006)


# ---- the price of planned jobs, made by hand -------------------------------------------------
@pytest.fixture
def study(root, tmp_path) -> Study:
    cfg, ref = smoke(root), reference(root)
    return Study(cfg, {r.name: r for r in sweep.scene_runs(cfg, ref)},
                 {r.name: r for r in sweep.hstop_runs(cfg, ref)}, str(tmp_path / "results"),
                 (str(root / "config" / "config.yaml"),), ref)


def _step(chain: str, k: int) -> PlannedJob:
    return PlannedJob("hstop_step", {"case": chain, "k": str(k)}, (f"hstop/{chain}/step~{k}.json",))


def test_a_chains_planned_step_carries_the_rest_of_its_chain(study):
    chain = next(iter(study.hstop_runs))
    first, third = plan_price.price_plan([_step(chain, 0), _step(chain, 2)], study)
    runs = ({}, {chain: study.hstop_runs[chain]})
    lo, up = (cost.estimate(study.config, b, runs=runs) for b in ("lower", "upper"))
    whole = cost.expected(lo, up).rules["hstop_step"].per_job[chain]
    assert first.core_s["expected"] == pytest.approx(whole)
    assert first.core_s["upper"] == pytest.approx(up.rules["hstop_step"].core_seconds)
    assert 0 < third.core_s["upper"] < first.core_s["upper"]
    assert first.unit == third.unit == f"chain:{chain}"  # one unit of the clock


def test_fixed_jobs_targets_and_totals(study):
    jobs = [PlannedJob("simulate", {"scene": name}, ("m.json",)) for name in study.runs]
    jobs += [PlannedJob("fit_laws", {}, ("fits.csv",)), PlannedJob("all")]
    priced = plan_price.price_plan(jobs, study)
    # the fastest and slowest fit_laws job measured, expected at the default run's
    lo, up = cost.FIXED_JOB_RANGE_S["fit_laws"]
    assert priced[-2].core_s == {"lower": lo, "expected": cost.FIXED_JOB_S["fit_laws"],
                                 "upper": up}
    assert lo < cost.FIXED_JOB_S["fit_laws"] <= up
    assert priced[-1].core_s == dict.fromkeys(plan_price.BOUNDS, 0.0) and not priced[-1].unit
    tot = plan_price.totals(priced, cores=2)
    for b in plan_price.BOUNDS:
        assert tot.wall_s[b] >= tot.core_s[b] / 2
        assert tot.wall_s[b] >= max(p.wall(b) for p in priced) + priced[-2].core_s[b]
    text = banner.banner_text(priced, study, cores=2)
    assert "| fit_laws | 1 |" in text and "| all | 1 | 0.00 | 0.00 | 0.00 |" in text
    wall = re.search(r"\| wall on 2 cores \| \| (.+) \| (.+) \| (.+) \|", text).groups()
    assert all(w.endswith((" s", " min")) for w in wall)  # under an hour: minutes


def test_the_target_benchmark_reads_back_the_banner_as_printed(study):
    """benchmarks/target_walls.py, which sets each target's banner beside its measured wall
    time (docs/explanation/speed.md), reads the wall line the banner prints."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import target_walls

    jobs = [PlannedJob("simulate", {"scene": name}, ("m.json",)) for name in study.runs]
    priced = plan_price.price_plan(jobs + [PlannedJob("fit_laws", {}, ("f",))], study)
    tot = plan_price.totals(priced, cores=2)
    got = target_walls.banner_of("Building DAG of jobs...\n"
                                 + banner.banner_text(priced, study, cores=2))
    assert got["jobs"] == len(priced) and got["cores"] == 2
    for b in plan_price.BOUNDS:  # as printed: to the unit shown
        unit = 1.0 if tot.wall_s[b] < 60 else 60.0 if tot.wall_s[b] < 3600 else 360.0
        assert got[f"{b}_s"] == pytest.approx(tot.wall_s[b], abs=unit / 2 + 1e-9)
    assert target_walls.elapsed_of("\tElapsed (wall clock) time (h:mm:ss or m:ss): "
                                   "1:20:47\n") == 4847.0
    assert target_walls.elapsed_of("Elapsed (wall clock) time (h:mm:ss or m:ss): 0:49.62") \
        == pytest.approx(49.62)
    with pytest.raises(ValueError, match="no cost banner"):
        target_walls.banner_of("Building DAG of jobs...")
    # the clock: a run of 1,000 s; at 300 s it said 10m00s left (700 s were): 1.17 either
    # way; the line before 10 % of the work does not count
    lines = "".join(f"granflow progress: {done} % of the priced work done (1 of 9 scene "
                    f"runs), {el} elapsed, about {left} left at 1x the price\n"
                    for done, el, left in ((5, "0m10s", "1h30m00s"), (30, "5m00s", "10m00s"),
                                           (80, "15m00s", "1m40s")))
    clock = target_walls.clock_of(lines, 1000.0)
    assert clock["lines_after_10pct"] == 2
    assert clock["worst_ratio_after_10pct"] == pytest.approx(700 / 600)


def test_durations_read_as_a_person_reads_them():
    assert banner.duration(42) == "42 s"
    assert banner.duration(151) == "2.5 min"  # not "3 min" for a run of 2.5 min
    assert banner.duration(59 * 60) == "59 min"
    assert banner.duration(2.5 * 3600) == "2.5 h"


def test_a_ladder_study_is_priced_from_its_rungs_own_config(study):
    """One seed of the quick rung: its nested study runs the default sweep's scenes and
    chains of one bed, whose measured cost is a third of the default run's 12,388 core-s
    (3 beds; docs/explanation/speed.md)."""
    job = PlannedJob("ladder_study", {"rung": "quick", "seed": "1"}, ("fits.nc", "cost.json"))
    (p,) = plan_price.price_plan([job], study)
    assert p.ranks == plan_price.LADDER_THREADS
    assert p.core_s["lower"] < p.core_s["expected"] < p.core_s["upper"]
    assert 0.5 * 12388 / 3 < p.core_s["expected"] < 2 * 12388 / 3
    hstop_only = PlannedJob("ladder_study", {"rung": "hstop-base20x100", "seed": "1"}, ("f",))
    (h,) = plan_price.price_plan([hstop_only], study)
    nested = gconfig.load(Path(study.configfiles[0]),
                          overrides={"fidelity": "hstop-base20x100", "seeds": [1]})
    chains = {r.name: r for r in sweep.hstop_runs(nested, study.reference)}
    assert chains and h.core_s["upper"] >= cost.estimate(nested, "upper",
                                                         runs=({}, chains)).core_seconds


def test_the_banner_never_stops_a_run(study):
    class Broken:
        def needrun_jobs(self):
            raise RuntimeError("no DAG")

    assert banner.plan_banner(Broken(), study, 2).startswith("granflow estimate: not available")


def test_own_config_file_reaches_the_nested_study(root, tmp_path, study):
    """A config file of the user's (here a smaller h_stop range) is laid under the rung's
    preset for its nested study, as ladder_study passes it on."""
    own = tmp_path / "own.yaml"
    own.write_text(yaml.safe_dump({"hstop": {"max_probes": 2}}))
    job = PlannedJob("ladder_study", {"rung": "quick", "seed": "1"}, ("f",))
    (plain,) = plan_price.price_plan([job], study)
    small = Study(study.config, study.runs, study.hstop_runs, study.results,
                  (*study.configfiles, str(own)), study.reference)
    (capped,) = plan_price.price_plan([job], small)
    assert capped.core_s["upper"] < plain.core_s["upper"]


def test_the_convergence_runs_price_holds_their_measured_jobs(root):
    """The convergence study's runs (the default config's, measured on 2 cores and kept in
    reference/speed/cost-jobs.json): the sum of their jobs' measured wall lies inside the
    sum of their priced bounds, and the expected sum within 25 % of it. The runs at a small
    step (2e-5 s) are priced within the band one by one: a step is not priced at the cost
    of a step at 1e-4 s."""
    import json

    from granflow.studies import convergence

    cfg = gconfig.resolve(gconfig.read_yaml(root / "config" / "config.yaml"),
                          gconfig.project_presets())
    jobs = {j.name: j for j in convergence.jobs(cfg)}
    stored = json.loads((root / "reference" / "speed" / "cost-jobs.json").read_text())
    runs = [r for r in stored["dt_runs"] if r["name"] in jobs]
    assert len(runs) >= 10
    lo_band, up_band = cost.RUN_RATIO_BAND
    price = {r["name"]: plan_price.convergence_run_seconds(cfg, jobs[r["name"]]) for r in runs}
    measured = sum(r["job_wall"] for r in runs)
    assert lo_band * sum(price.values()) <= measured <= up_band * sum(price.values())
    assert sum(price.values()) == pytest.approx(measured, rel=0.25)
    for r in runs:
        if "_dt~2e-5_" in r["name"]:
            assert lo_band * price[r["name"]] <= r["job_wall"] <= up_band * price[r["name"]]
