"""profiles/default, the workflow profile of a local run: `snakemake` alone runs on
2 cores; a SLURM run that would inherit its cores is refused with the way out."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "profiles" / "default" / "config.yaml"
SLURM = ROOT / "profiles" / "slurm" / "config.yaml"


def smk(workdir: Path, *args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d",
           str(workdir), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=workdir,
                          env=env)


@pytest.fixture
def workdir(tmp_path):
    (tmp_path / "config").mkdir()
    shutil.copy(ROOT / "tests" / "data" / "tiny_config.yaml", tmp_path / "config" / "config.yaml")
    return tmp_path


def test_default_profile_keys():
    prof = yaml.safe_load(DEFAULT.read_text())
    assert prof == {"cores": 2, "show-failed-logs": True, "rerun-incomplete": True}
    # Snakemake lets the workflow profile win key by key over a --profile: the two agree on
    # every key they share, and the default sets none of the cluster's own keys
    slurm = yaml.safe_load(SLURM.read_text())
    assert {k: slurm[k] for k in prof.keys() & slurm.keys()} == \
        {k: prof[k] for k in prof.keys() & slurm.keys()}
    assert not prof.keys() & {"jobs", "executor", "retries", "default-resources",
                              "set-resources", "latency-wait"}


def test_snakemake_without_cores_uses_the_default_profile(workdir):
    out = smk(workdir, "-n")
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-3000:]
    assert f"workflow specific profile {ROOT / 'profiles' / 'default'}" in text


def test_slurm_run_inheriting_the_default_cores_is_refused(workdir):
    pytest.importorskip("snakemake_executor_plugin_slurm")
    # SLURM's commands that refuse: were the refusal missing, nothing reaches a real SLURM
    fake = workdir / "fake-slurm"
    fake.mkdir()
    for name in ("sbatch", "squeue", "sacct", "scancel", "sinfo", "srun"):
        (fake / name).write_text("#!/bin/sh\necho fake SLURM >&2\nexit 1\n")
        (fake / name).chmod(0o755)
    env = {**os.environ, "PATH": f"{fake}{os.pathsep}{os.environ.get('PATH', '')}"}
    out = smk(workdir, "--profile", str(ROOT / "profiles" / "slurm"), "--slurm-no-account",
              env=env)
    text = " ".join((out.stdout + out.stderr).split())
    assert out.returncode != 0
    assert "cores: 2 would cap every job's threads" in text, text[-3000:]
    assert "--workflow-profile none" in text
    assert "submitted" not in text  # refused in onstart, before any job
