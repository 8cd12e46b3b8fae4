"""The Snakemake workflow on the default config (dry runs) and on a tiny sweep (real runs)."""

import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr
import yaml
from helpers import dry_run_jobs

SNAKEMAKE = [sys.executable, "-m", "snakemake"]


def smk(root: Path, workdir: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = SNAKEMAKE + ["-s", str(root / "Snakefile"), "-d", str(workdir), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600)


def run_name(root: Path, workdir: Path, point: str) -> str:
    """The directory of the first seed's run of scene point ``point`` of the workdir's config."""
    from granflow.model import config as gconfig
    from granflow.model import sweep

    presets = root / "config" / "presets"
    cfg = gconfig.load(workdir / "config" / "config.yaml", presets)
    ref = gconfig.load(root / "config" / "config.yaml", presets)
    return next(r.name for r in sweep.scene_runs(cfg, ref) if r.point.name == point)


@pytest.fixture
def workdir(tmp_path, root):
    (tmp_path / "config").mkdir()
    shutil.copy(root / "tests" / "data" / "tiny_config.yaml", tmp_path / "config" / "config.yaml")
    return tmp_path


def test_dry_run_default_config_lists_the_sweep(root, tmp_path):
    shutil.copytree(root / "config", tmp_path / "config")
    out = smk(root, tmp_path, "-n", "--cores", "2")
    assert out.returncode == 0, out.stderr
    text = out.stdout + out.stderr
    assert "simulate" in text and "reduce_profiles" in text


def test_one_benchmark_layout_and_the_report_reads_its_files(root, tmp_path):
    """Every job of every target (the sweep, the report, the studies) benchmarks to
    results/benchmarks/<rule>/...; the report's cost table reads them as inputs; no job
    writes under benchmarks/ (the tracked scripts) and none runs Snakemake's --report."""
    shutil.copytree(root / "config", tmp_path / "config")
    out = smk(root, tmp_path, "-n", "--cores", "2", "all", "report", "convergence", "ablation")
    assert out.returncode == 0, out.stderr[-3000:]
    jobs = dry_run_jobs(out.stdout)
    targets = {"all", "report", "convergence", "ablation"}
    rules = {j["rule"] for j in jobs}
    assert {"simulate", "hstop_step", "report_tables", "convergence_job", "ablation_scene",
            "fig02"} <= rules
    for job in jobs:
        if job["rule"] in targets:
            assert "benchmark" not in job and "output" not in job, job
            continue
        assert job["benchmark"].startswith(f"results/benchmarks/{job['rule']}/"), job
    assert not any(j.get("output", "").endswith("report.html") for j in jobs)

    # the cost table's inputs: every benchmark file of the jobs the report shows (on the tiny
    # sweep, which has no h_stop chain: a dry run cannot unroll a chain not yet run)
    shutil.copy(root / "tests" / "data" / "tiny_config.yaml", tmp_path / "config" / "config.yaml")
    out = smk(root, tmp_path, "-n", "--cores", "2", "report")
    assert out.returncode == 0, out.stderr[-3000:]
    jobs = dry_run_jobs(out.stdout)
    inputs = next(j for j in jobs if j["rule"] == "report_tables")["input"].split(", ")
    shown = [j["benchmark"] for j in jobs if j["rule"] not in ("report_tables", "report")]
    # simulate, reduce, collect, fit, the figures the tiny grid feeds (fig04, fig05, fig08,
    # fig09, fig11 to fig13: no h_stop chain, so no fig03, fig06 or fig07, and one Gamma > 0,
    # so no fig10), fig02
    figures = sorted(j["benchmark"].split("/")[-1] for j in jobs if "figure" in j["rule"])
    assert figures == [f"{f}.tsv" for f in ("fig04", "fig05", "fig08", "fig09", "fig11",
                                            "fig12", "fig13")], figures
    assert len(shown) == 2 + 2 + 1 + 1 + 7 + 1
    assert sorted(f for f in inputs if "/benchmarks/" in f) == sorted(shown)


def test_lint_check_allows_only_the_conda_lint(root):
    spec = importlib.util.spec_from_file_location("lint", root / ".ci" / "snakemake_lint.py")
    lint = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(lint)
    conda = ("Lints for rule simulate (line 1, /w/workflow/rules/simulate.smk):\n"
             "    * Specify a conda environment or container for each rule.:\n"
             "      This way, the used software for each specific step is documented, and the\n")
    mixed = ("Lints for snakefile /w/workflow/rules/analysis.smk:\n"
             "    * Mixed rules and functions in same snakefile.:\n"
             "      Small one-liner functions used only once should be defined as lambdas.\n")
    assert lint.disallowed(conda) == []
    assert lint.disallowed(conda + mixed) == [
        "Lints for snakefile /w/workflow/rules/analysis.smk: Mixed rules and functions in "
        "same snakefile."]


@pytest.mark.parametrize("edit, message", [
    ({"grid": [{"id": "x", "regime": "gravity", "lambda_over_d": 3, "theta": 95,
                "N": [12500], "gamma": [0]}]}, "'grid[0].theta' = 95: must be < 90"),
    ({"grid": [{"id": "x", "regime": "gravity", "lambda_over_d": 3, "theta": 24,
                "N": [12500], "gamma": [-1]}]}, "'grid[0].gamma[0]' = -1: must be >= 0"),
    ({"colour": "red"}, "unknown key(s) ['colour'] in the config"),
])
def test_schema_refuses_bad_values_before_running(root, workdir, edit, message):
    cfg = yaml.safe_load((workdir / "config" / "config.yaml").read_text())
    cfg.update(edit)
    (workdir / "config" / "config.yaml").write_text(yaml.safe_dump(cfg))
    out = smk(root, workdir, "-n", "--cores", "1")
    assert out.returncode != 0
    assert message in out.stdout + out.stderr


@pytest.mark.liggghts
def test_tiny_sweep_runs_and_config_edits_rerun_exactly_what_depends(root, workdir):
    out = smk(root, workdir, "--cores", "2")
    assert out.returncode == 0, out.stderr[-3000:]
    run = run_name(root, workdir, "theta~24/N~12500/gamma~0/dl~0.333")
    nc = workdir / f"results/scenes/{run}/profiles.nc"
    with xr.open_dataset(nc) as ds:
        for name in ("phi", "vx", "vy", "vz", "T", "sigma_xx", "sigma_yy", "sigma_zz",
                     "sigma_xz", "shear_rate"):
            assert name in ds and ds[name].attrs.get("units"), name
        assert ds.attrs["liggghts_version"].startswith("LIGGGHTS")
        assert ds.attrs["seed"] == 1 and "granflow_version" in ds.attrs
        assert float(ds["phi"].max()) > 0.3
    log = (workdir / f"logs/simulate/{run}.log").read_text()
    assert "segment 1 done" in log
    bench = workdir / f"results/benchmarks/simulate/{run}.tsv"
    assert bench.read_text().startswith("s\t")

    # the report: its pages from its inputs, no nested Snakemake, nothing under benchmarks/
    rep = smk(root, workdir, "--cores", "1", "report")
    assert rep.returncode == 0, rep.stderr[-3000:]
    pages = workdir / "results" / "report"
    index = (pages / "index.html").read_text()
    for page in ("fits.html", "runs.html", "cost.html"):
        assert f"href='{page}'" in index and (pages / page).stat().st_size > 0
    cost = (pages / "cost.html").read_text()
    assert "<td class='text'>simulate</td><td>2</td>" in cost
    assert "<td class='text'>fig02</td><td>1</td>" in cost
    assert not (pages / "report.html").exists() and not (workdir / "benchmarks").exists()

    # one more angle: only its own jobs
    cfg_path = workdir / "config" / "config.yaml"
    cfg = yaml.safe_load(cfg_path.read_text())
    cfg["grid"].append({"id": "t28", "regime": "gravity", "lambda_over_d": 3, "theta": 28,
                        "N": [12500], "gamma": [0]})
    cfg_path.write_text(yaml.safe_dump(cfg))
    dry = smk(root, workdir, "-n", "--cores", "2", "--quiet", "rules")
    text = dry.stdout + dry.stderr
    assert dry.returncode == 0, text
    assert "simulate        1" in text.replace("\t", " ") or "simulate 1" in " ".join(text.split())

    # a material value changes every simulation
    cfg["material"] = {"friction_pp": 0.45}
    cfg_path.write_text(yaml.safe_dump(cfg))
    dry = smk(root, workdir, "-n", "--cores", "2", "--quiet", "rules")
    text = " ".join((dry.stdout + dry.stderr).split())
    assert "simulate 3" in text, text
