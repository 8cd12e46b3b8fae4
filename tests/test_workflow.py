"""The Snakemake workflow on the default config (dry runs) and on a tiny sweep (real runs)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr
import yaml

SNAKEMAKE = [sys.executable, "-m", "snakemake"]


def smk(root: Path, workdir: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = SNAKEMAKE + ["-s", str(root / "Snakefile"), "-d", str(workdir), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600)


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
    nc = workdir / "results/scenes/theta~24/N~400/gamma~0/dl~0.333/profiles.nc"
    with xr.open_dataset(nc) as ds:
        for name in ("phi", "vx", "vy", "vz", "T", "sigma_xx", "sigma_yy", "sigma_zz",
                     "sigma_xz", "shear_rate"):
            assert name in ds and ds[name].attrs.get("units"), name
        assert ds.attrs["liggghts_version"].startswith("LIGGGHTS")
        assert ds.attrs["seed"] == 1 and "granflow_version" in ds.attrs
        assert float(ds["phi"].max()) > 0.3
    log = (workdir / "logs/simulate/theta~24/N~400/gamma~0/dl~0.333.log").read_text()
    assert "segment 1 done" in log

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
