"""The convergence study: its jobs, the table built from synthetic rows, the workflow dry run."""

import math
import shutil
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from granflow.model import config as gconfig
from granflow.studies import convergence


def row(kind, knob, value, dt, **kw):
    base = {"job": f"{kind}-{knob}-{value}", "kind": kind, "knob": knob, "value": value,
            "dt": dt, "base_over_d": 8.0, "v_s": math.nan, "xi": math.nan, "phi": math.nan,
            "h_stop": math.nan, "restitution": math.nan, "wall_seconds": math.nan,
            "particle_steps": math.nan, "simulated_time": 1.0, "status": "ok", "note": ""}
    base.update(kw)
    return base


@pytest.fixture
def rows():
    return [
        row("gravity", "dt", 1e-4, 1e-4, v_s=1.1, xi=2.2, phi=0.58, wall_seconds=10,
            particle_steps=1e7),
        row("gravity", "dt", 2e-5, 2e-5, v_s=1.0, xi=2.0, phi=0.60, wall_seconds=50,
            particle_steps=5e7),
        row("gravity", "bin_width", 1.0, 1e-4, v_s=0.9, xi=2.0, phi=0.57, wall_seconds=10.2,
            particle_steps=1e7),
        row("gravity", "bin_width", 0.5, 1e-4, v_s=1.0, xi=2.0, phi=0.58, wall_seconds=10.1,
            particle_steps=1e7),
        row("hstop", "hstop_dt", 1e-4, 1e-4, h_stop=3.0, wall_seconds=20, particle_steps=2e7,
            status="converged"),
        row("hstop", "hstop_dt", 5e-5, 5e-5, h_stop=3.5, wall_seconds=40, particle_steps=4e7,
            status="converged"),
        row("restitution", "dt", 1e-6, 1e-6, restitution=0.600, wall_seconds=2),
        row("restitution", "dt", 1e-4, 1e-4, restitution=0.590, wall_seconds=1),
        row("gravity", "dt", 2e-4, 2e-4, status="failed", wall_seconds=3),
    ]


def test_errors_are_against_the_most_expensive_variant(rows):
    df = convergence.table(rows).set_index(["kind", "knob", "value"])
    ref = df.loc[("gravity", "dt", 2e-5)]
    assert bool(ref["reference"]) and ref["err_v_s"] == 0 and ref["cost_ratio"] == 1
    cheap = df.loc[("gravity", "dt", 1e-4)]
    assert cheap["err_v_s"] == pytest.approx(0.1)        # relative
    assert cheap["err_xi"] == pytest.approx(0.1)
    assert cheap["err_phi"] == pytest.approx(0.02)       # absolute
    assert cheap["cost_ratio"] == pytest.approx(0.2)
    failed = df.loc[("gravity", "dt", 2e-4)]
    assert not failed["reference"] and math.isnan(failed["err_v_s"])
    hs = df.loc[("hstop", "hstop_dt", 1e-4)]
    assert hs["err_h_stop"] == pytest.approx(0.5)        # absolute, in d


def test_bins_refer_to_the_finest_and_restitution_fills_the_flow_rows(rows):
    df = convergence.table(rows).set_index(["kind", "knob", "value"])
    assert bool(df.loc[("gravity", "bin_width", 0.5), "reference"])
    assert df.loc[("gravity", "bin_width", 1.0), "err_v_s"] == pytest.approx(0.1)
    assert bool(df.loc[("restitution", "dt", 1e-6), "reference"])
    assert df.loc[("restitution", "dt", 1e-4), "err_restitution"] == pytest.approx(0.01)
    # the restitution resolved at the flow row's dt, from the collision runs
    assert df.loc[("gravity", "dt", 1e-4), "restitution"] == pytest.approx(0.59)
    assert math.isnan(df.loc[("gravity", "dt", 2e-5), "restitution"])


def test_outputs_are_written(rows, tmp_path):
    csv, nc, png = tmp_path / "c.csv", tmp_path / "c.nc", tmp_path / "e.png"
    df = convergence.write_outputs(rows, csv, nc, png, attrs={"convergence": {"a": 1}})
    assert csv.exists() and png.stat().st_size > 1000
    with xr.open_dataset(nc) as ds:
        assert ds.sizes["run"] == len(df)
        assert ds["wall_seconds"].attrs["units"] == "s"
        assert int(ds["reference"].sum()) == 4


def test_json_round_trip_keeps_nan(rows, tmp_path):
    path = tmp_path / "rows.json"
    path.write_text(convergence.job_json(rows))
    back = convergence.load_rows([path])
    assert len(back) == len(rows) and math.isnan(back[0]["h_stop"])


def test_observables_of_a_synthetic_exponential_profile():
    d = 0.006
    z = (np.arange(40) + 0.5) * 0.5 * d
    H = 12 * d
    v = np.where(z <= H, 2.0 * np.sqrt(9.81 * d) * -np.expm1(-z / (3 * d)) /
                 -np.expm1(-H / (3 * d)), np.nan)
    phi = np.where(z <= H, 0.6, 0.0)
    ds = xr.Dataset({"phi": ("z", phi), "vx": ("z", v),
                     "free_surface": ("time", np.full(8, H))}, coords={"z": z})
    obs = convergence.observables(ds, d)
    assert obs["v_s"] == pytest.approx(2.0, rel=1e-3)
    assert obs["xi"] == pytest.approx(3.0, rel=1e-3)
    assert obs["phi"] == pytest.approx(0.6)


def test_jobs_of_the_default_config_share_the_default_run(root):
    cfg = gconfig.load(root / "config" / "config.yaml")
    names = [j.name for j in convergence.jobs(cfg)]
    assert len(names) == len(set(names))
    c = cfg["convergence"]
    # the default run serves both the dt and the base series: one job
    assert sum(n.startswith("gravity_") for n in names) == len(c["dt"]) + len(c["bases_over_d"]) - 1
    assert "restitution" in names and any(n.startswith("hstop_dt~") for n in names)
    sc = convergence.job_scene(cfg, convergence.default_job(cfg, "gravity"))
    assert sc.theta_deg == c["gravity"]["theta"] and sc.mpi_ranks == 1
    assert sc.nominal_height_over_d() == pytest.approx(c["h_over_d"], rel=0.01)


def test_dry_run_of_the_convergence_target(root, tmp_path):
    shutil.copytree(root / "config", tmp_path / "config")
    out = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(root / "Snakefile"),
                          "-d", str(tmp_path), "-n", "--cores", "2", "convergence"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    text = out.stdout + out.stderr
    assert "convergence_job" in text and "convergence_table" in text


def test_every_default_job_builds_its_scene(root):
    cfg = gconfig.load(root / "config" / "config.yaml")
    for job in convergence.jobs(cfg):
        if job.kind in ("gravity", "vibration", "short"):
            sc = convergence.job_scene(cfg, job)
            assert sc.dt == pytest.approx(job.dt, rel=0.05)
            assert sc.box.lx_over_d == job.base_over_d
            if job.kind == "short":
                assert sc.timing.segment_time == cfg["convergence"]["short_time"]
    short = [j for j in convergence.jobs(cfg) if j.kind == "short"]
    default = convergence.job_scene(cfg, convergence.default_job(cfg, "gravity"))
    # a short run restarts from the default run: same beads on the same base
    assert all(convergence.job_scene(cfg, j).n_particles == default.n_particles for j in short)
