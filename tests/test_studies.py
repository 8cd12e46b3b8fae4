"""Studies apart: their own directories, runs named by every input that shapes them, one run
per seed, the cost banner counting what Snakemake plans, and the end-of-run summary (the
clock's tests are in test_progress.py)."""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from granflow.engine import launch, liggghts_input
from granflow.model import config as gconfig
from granflow.model import sweep
from granflow.present import report

SNAKEMAKE = [sys.executable, "-m", "snakemake"]


def smk(root: Path, workdir: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = SNAKEMAKE + ["-s", str(root / "Snakefile"), "-d", str(workdir), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=workdir)


def job_counts(text: str) -> dict[str, int]:
    """The 'Job stats' table of a Snakemake run or dry run: rule -> jobs."""
    if "Job stats:" not in text:
        return {}
    out = {}
    for line in text.split("Job stats:")[1].splitlines()[3:]:
        m = re.fullmatch(r"(\w+)\s+(\d+)", line.strip())
        if not m:
            break
        out[m.group(1)] = int(m.group(2))
    return out


def banner_left(text: str) -> tuple[int, int]:
    m = re.search(r"left to run: (\d+) of \d+ scene runs, (\d+) of \d+ h_stop chains", text)
    assert m, text[-3000:]
    return int(m.group(1)), int(m.group(2))


def reference(root: Path) -> dict:
    return gconfig.load(root / "config" / "config.yaml", root / "config" / "presets")


# ---- names ----------------------------------------------------------------------------------

def test_the_reproduction_keeps_plain_names_and_a_mu_r_change_gets_new_ones(root):
    ref = reference(root)
    plain = [r.name for r in sweep.scene_runs(ref, ref)]
    assert plain[0] == "theta~24/N~12500/gamma~0/dl~0.333/seed~1"
    assert all(re.fullmatch(r"theta~[^/]+/N~\d+/gamma~[^/]+/dl~[\d.]+/seed~[123]", n)
               for n in plain)
    rf = gconfig.load(root / "config" / "config.yaml",
                      overrides={"material": {"rolling_friction": 0.05}})
    renamed = [r.name for r in sweep.scene_runs(rf, ref)]
    chains = [r.name for r in sweep.hstop_runs(rf, ref)]
    assert len(renamed) == len(plain) and not set(renamed) & set(plain)
    assert all(re.search(r"/p~[0-9a-f]{8}/seed~[123]$", n) for n in renamed + chains)
    assert not set(chains) & {r.name for r in sweep.hstop_runs(ref, ref)}
    # a knob of the analysis only (not of a run) keeps every run's name
    fits_only = gconfig.load(root / "config" / "config.yaml",
                             overrides={"analysis": {"include_unsteady": True}})
    assert [r.name for r in sweep.scene_runs(fits_only, ref)] == plain


def test_a_mu_r_change_reruns_under_a_new_name_in_snakemakes_plan(root, tmp_path):
    """Without config/ in the working directory, -d finds the project's beside the
    Snakefile; every simulate job of the changed config writes a tagged directory."""
    (tmp_path / "rf05.yaml").write_text("material: {rolling_friction: 0.05}\n")
    out = smk(root, tmp_path, "-n", "--cores", "2", "--configfile=rf05.yaml", "scenes")
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-3000:]
    outputs = re.findall(r"output: (results/scenes/\S+)/run/manifest.json", text)
    rf = gconfig.load(root / "config" / "config.yaml",
                      overrides={"material": {"rolling_friction": 0.05}})
    assert sorted(outputs) == sorted(f"results/scenes/{r.name}"
                                     for r in sweep.scene_runs(rf, reference(root)))
    # every scene of the quick preset once per seed (three)
    assert all("/p~" in o for o in outputs) and len(outputs) == 22 * 3


def test_study_roots(root):
    ref = reference(root)
    assert sweep.study_root(ref) == ("results", "logs")
    assert sweep.study_root({**ref, "study": "mine"}) == ("results/study~mine",
                                                         "logs/study~mine")
    with pytest.raises(gconfig.ConfigError, match="study"):
        gconfig.load(root / "config" / "config.yaml", overrides={"study": "a/b"})


# ---- realizations ---------------------------------------------------------------------------

def test_seeds_one_run_each_same_seed_same_bytes_two_seeds_two_beds(root, tmp_path):
    cfg = gconfig.load(root / "config" / "config.yaml", overrides={"seeds": [1, 2]})
    assert sweep.seeds(cfg) == [1, 2]
    assert sweep.seeds(gconfig.load(root / "config" / "config.yaml",
                                    overrides={"seed": 3})) == [3]  # the scalar key
    runs = sweep.scene_runs(cfg, reference(root))
    assert len(runs) == 2 * len(sweep.points(cfg))
    assert {r.name.rsplit("/", 1)[1] for r in runs} == {"seed~1", "seed~2"}
    assert len(sweep.hstop_runs(cfg)) == 2 * len(sweep.hstop_cases(cfg))
    point = runs[0].point
    files = {}
    for label, seed in (("a", 1), ("b", 1), ("c", 2)):
        scene = sweep.scene(cfg, point, seed=seed)
        assert sweep.scene_params(sweep.for_seed(cfg, seed), point)["seed"] == seed
        assert sweep.hstop_scene_params(sweep.for_seed(cfg, seed),
                                        sweep.hstop_cases(cfg)[0])["seed"] == seed
        liggghts_input.write_scene_files(scene, tmp_path / label, point.name)
        files[label] = (tmp_path / label / "initial.data").read_bytes()
    assert files["a"] == files["b"]  # the same seed: the same bed and pack, byte for byte
    assert files["a"] != files["c"]  # another seed: another bed
    bed = [line for line in files["a"].decode().splitlines() if re.match(r"^\d+ 2 ", line)]
    bed2 = [line for line in files["c"].decode().splitlines() if re.match(r"^\d+ 2 ", line)]
    assert bed and bed != bed2


def test_two_seeds_in_snakemakes_plan(root, tmp_path):
    out = smk(root, tmp_path, "scenes", "-n", "--cores", "2", "--quiet", "rules", "--config",
              "seeds=[1, 2]")
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-3000:]
    assert job_counts(text)["simulate"] == 44
    assert banner_left(text) == (44, 0)  # the scenes target plans no h_stop chain


# ---- the banner counts what Snakemake plans ---------------------------------------------------

def _fake_finished(workdir: Path, cfg: dict, ref: dict) -> None:
    """Outputs of every scene run and h_stop chain, as a finished run leaves them."""
    for r in sweep.scene_runs(cfg, ref):
        d = workdir / "results" / "scenes" / r.name
        (d / "run").mkdir(parents=True)
        (d / "run" / "manifest.json").write_text(json.dumps({"steady": True}))
        (d / "profiles.nc").write_text("")
        bench = workdir / "results" / "benchmarks" / "simulate" / f"{r.name}.tsv"
        bench.parent.mkdir(parents=True)
        bench.write_text("s\n1\n")
    for r in sweep.hstop_runs(cfg, ref):
        d = workdir / "results" / "hstop" / r.name
        d.mkdir(parents=True)
        (d / "step~0.json").write_text(json.dumps({"status": "converged"}))
        (d / "hstop.json").write_text(json.dumps({"status": "converged"}))
        bench = workdir / "results" / "benchmarks" / "hstop_step" / r.name / "step~0.tsv"
        bench.parent.mkdir(parents=True)
        bench.write_text("s\n1\n")


def test_banner_counts_what_snakemake_runs_for_a_params_changed_config(root, tmp_path):
    (tmp_path / "config").mkdir()
    cfg = yaml.safe_load((root / "tests" / "data" / "tiny_config.yaml").read_text())
    cfg["hstop"] = {"grid": [{"id": "h", "lambda_over_d": 3, "theta": [28], "gamma": [0]}],
                    "rows": "all", "h_max_over_d": 6, "tolerance_over_d": 1.0}
    (tmp_path / "config" / "config.yaml").write_text(yaml.safe_dump(cfg))
    ref = reference(root)
    _fake_finished(tmp_path, gconfig.load(tmp_path / "config" / "config.yaml",
                                          root / "config" / "presets"), ref)
    for extra, left in (([], (0, 0)),
                        (["--config", "material={rolling_friction: 0.05}"], (2, 1)),
                        (["--config", "seeds=[1, 2]"], (2, 1)),
                        (["--config", "steady={window: 0.098, drift_tolerance: 0.05}"],
                         (2, 0))):
        out = smk(root, tmp_path, "-n", "--cores", "2", *extra, "--quiet", "rules")
        text = out.stdout + out.stderr
        assert out.returncode == 0, text[-3000:]
        jobs = job_counts(text)
        assert banner_left(text) == left, extra
        assert (jobs.get("simulate", 0), jobs.get("hstop_step", 0)) == left, (extra, jobs)


# ---- h_stop-only and scenes-only studies ------------------------------------------------------

def test_hstop_only_and_scenes_only_targets(root, tmp_path):
    (tmp_path / "h.yaml").write_text("fidelity: smoke\nstudy: hs\n")
    out = smk(root, tmp_path, "-n", "--cores", "2", "--configfile=h.yaml", "hstop")
    text = out.stdout + out.stderr
    assert out.returncode == 0 and "Traceback" not in text, text[-3000:]
    jobs = job_counts(text)
    assert jobs["hstop_step"] == 1 and "simulate" not in jobs
    assert "results/study~hs/hstop/hstop.nc" in text
    out = smk(root, tmp_path, "-n", "--cores", "2", "--configfile=h.yaml", "scenes")
    jobs = job_counts(out.stdout + out.stderr)
    assert jobs["simulate"] == 2 and "hstop_step" not in jobs and "fit_laws" not in jobs


def test_all_makes_fig02_and_the_report_index(root, tmp_path):
    out = smk(root, tmp_path, "-n", "--cores", "2", "--quiet", "rules", "--config",
              "fidelity=smoke")
    jobs = job_counts(out.stdout + out.stderr)
    assert out.returncode == 0, (out.stdout + out.stderr)[-3000:]
    assert jobs["fig02"] == 1 and jobs["report_tables"] == 1


# ---- policy out of the workflow ---------------------------------------------------------------

def test_common_smk_only_builds_targets(root):
    text = (root / "workflow" / "rules" / "common.smk").read_text()
    assert len(text.splitlines()) < 200
    assert "os.environ" not in text and "import os" not in text
    assert not re.search(r"sys\.argv\[\d+\]|for a in sys\.argv", text)  # handed on, not parsed
    assert "validate(" not in text  # resolve() validates once


def test_launch_policy():
    assert launch.mpi_launcher(1, "local", {}) is None
    assert launch.mpi_launcher(2, "local", {}) == "mpirun"
    assert launch.mpi_launcher(2, "slurm", {}) == "srun"
    assert launch.mpi_launcher(2, "local", {"SLURM_JOB_ID": "7"}) == "srun"
    assert launch.cpus_per_task(4, "slurm", {}) == 1 and launch.cpus_per_task(1, "slurm", {}) == 1
    env = {"SLURM_JOB_ID": "7", "PMIX_RANK": "0", "PMI_FD": "3", "HOME": "/h"}
    assert launch.prepare(None, 1, None, env) == 1 and env == {"HOME": "/h"}
    env = {"SLURM_JOB_ID": "7"}
    assert launch.prepare("srun", 2, 8, env) == 8 and env["GRANFLOW_MPIRUN"] == "srun"
    env = {"GRANFLOW_MPIRUN": "mpiexec"}
    assert launch.prepare("mpirun", 2, None, env) == 2 and env["GRANFLOW_MPIRUN"] == "mpiexec"


def test_default_profile_refusal(tmp_path):
    (tmp_path / "profiles" / "default").mkdir(parents=True)
    msg = launch.default_profile_refusal(["--profile", "profiles/slurm"], "slurm", 2, tmp_path)
    assert "cap every job's threads" in msg and "--workflow-profile none" in msg
    assert launch.default_profile_refusal(["--cores", "64"], "slurm", 64, tmp_path) == ""
    assert launch.default_profile_refusal(["-c8"], "slurm", 8, tmp_path) == ""
    assert launch.default_profile_refusal([], "local", 2, tmp_path) == ""


def test_long_params_print_as_a_digest():
    big = sweep.Digest({"scene": {"material": {"d": 0.006}, "n": list(range(500))}})
    assert len(repr(big)) == 10 and repr(big) != repr(sweep.Digest({"scene": {}}))
    assert big["scene"]["n"][-1] == 499  # the data itself is whole


# ---- the end-of-run summary ------------------------------------------------------------------

def test_summary_lists_unsteady_scenes_undecided_chains_and_failed_fits(tmp_path):
    res, logs = tmp_path / "results", tmp_path / "logs"
    for name, steady in (("s1/seed~1", True), ("s2/seed~1", False)):
        (res / "scenes" / name / "run").mkdir(parents=True)
        (res / "scenes" / name / "run" / "manifest.json").write_text(json.dumps(
            {"steady": steady, "verdict": {"reason": "drift 0.3 > 0.02"}}))
    for name, status, und in (("c1/seed~1", "converged", 0), ("c2/seed~1", "converged", 2),
                              ("c3/seed~1", "undecided", 1)):
        (res / "hstop" / name).mkdir(parents=True)
        (res / "hstop" / name / "hstop.json").write_text(json.dumps(
            {"status": status, "n_undecided": und, "kind": "value"}))
    (res / "tables").mkdir()
    (res / "tables" / "fits.csv").write_text(
        "parameter,condition,value,std,n_points,paper_value,rel_deviation,status\n"
        "L,gamma=0,2,0.4,8,4.73,-0.58,ok\nkappa,theta=20,,,1,0.112,,failed: too few points\n")
    problems = report.run_problems(res, logs, ["s1/seed~1", "s2/seed~1", "s3/seed~1"],
                                   ["c1/seed~1", "c2/seed~1", "c3/seed~1"])
    assert [(p.kind, p.what.split(":")[0]) for p in problems] == [
        ("unsteady scene", "s2/seed~1"), ("undecided h_stop chain", "c2/seed~1"),
        ("undecided h_stop chain", "c3/seed~1"), ("failed fit", "kappa [theta=20]")]
    assert problems[0].file == str(logs / "simulate" / "s2/seed~1.log")
    assert "drift 0.3 > 0.02" in problems[0].what
    text = report.summary_text(problems)
    assert text.startswith("granflow summary: 1 unsteady scenes, 2 undecided h_stop chains, "
                           "1 failed fits")
    page = report.one_page([], res / "tables" / "fits.csv", "t", problems=problems)
    assert "What went wrong: 4 item(s)" in page and "s2/seed~1.log" in page


# ---- an own study after a reproduction --------------------------------------------------------

def _digests(paths: list[Path]) -> dict[str, str]:
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in paths}


@pytest.mark.liggghts
@pytest.mark.slow
def test_own_study_after_a_reproduction_leaves_it_byte_identical(root, tmp_path):
    from test_own_sweep import recipe

    (tmp_path / "config").mkdir()
    shutil.copy(root / "tests" / "data" / "tiny_config.yaml", tmp_path / "config" / "config.yaml")
    out = smk(root, tmp_path, "--cores", "2")
    assert out.returncode == 0, (out.stdout + out.stderr)[-4000:]
    assert "granflow summary:" in out.stderr
    res = tmp_path / "results"
    kept = [res / "sweep" / "sweep.nc", res / "tables" / "fits.csv",
            *sorted((res / "figures").glob("fig*.png")), res / "report" / "index.html"]
    # fig02 and the figures the tiny grid feeds (fig04, fig05, fig08, fig09, fig11-13: no
    # h_stop chain, and one Gamma > 0, so no fig10)
    assert len(kept) == 2 + 8 + 1 and all(p.stat().st_size > 0 for p in kept)
    before = _digests(kept)

    yaml_text, commands = recipe(root)
    assert yaml.safe_load(yaml_text).get("study"), "the README's recipe names its study"
    (tmp_path / "my_sweep.yaml").write_text(yaml_text)
    tiny = ("timing={dt: 1.0e-4, settle_time: 0.1, tilt_time: 0.05, segment_time: 0.098, "
            "max_time: 0.196, average_time: 0.098, launch_time: 0.05}")
    run = [c for c in commands if "snakemake" in c and " -n" not in c][0].split()[1:]
    out = smk(root, tmp_path, *run, "--cores", "2", "--config", tiny,
              "steady={window: 0.098}")
    assert out.returncode == 0, (out.stdout + out.stderr)[-4000:]
    study = res / f"study~{yaml.safe_load(yaml_text)['study']}"
    assert (study / "sweep" / "sweep.nc").stat().st_size > 0
    assert (study / "tables" / "fits.csv").stat().st_size > 0
    assert _digests(kept) == before


# ---- the docs match the presets ---------------------------------------------------------------

def test_config_readme_preset_table_matches_the_presets(root):
    text = (root / "config" / "README.md").read_text()
    for name in ("smoke", "quick"):
        preset = yaml.safe_load((root / "config" / "presets" / f"{name}.yaml").read_text())
        row = next(line for line in text.splitlines() if line.startswith(f"| `{name}`"))
        cells = [c.strip() for c in row.split("|")[1:-1]]
        box = preset["box"]
        assert cells[1] == f"{box['lx_over_d']}d × {box['ly_over_d']}d", row
        t = preset["timing"]
        assert cells[2] == f"{t['dt']:g} s".replace("0.0001", "1e-4"), row
        assert cells[3] == f"{t['segment_time']:g} / {t['max_time']:g} / " \
                           f"{t['average_time']:g} s", row
        thetas = {th for r in preset["hstop"]["rows"].values() for th in r["theta"]}
        listed = re.findall(r"θ = ([0-9, and]+)°", cells[5])
        named = {int(x) for group in listed for x in re.findall(r"\d+", group)}
        assert named == thetas, (name, named, thetas)
        hs = preset["hstop"]
        assert f"h ≤ {hs['h_max_over_d']:g}d" in cells[5]
        assert f"±{hs['tolerance_over_d']:g}d" in cells[5]


def test_docs_read_as_documentation(root):
    for path in [root / "README.md", root / "config" / "README.md", *(root / "docs").rglob("*.md"),
                 *(root / "workflow" / "rules").glob("*.smk")]:
        assert not re.search(r"\bissues? \d+", path.read_text()), path
