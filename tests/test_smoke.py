"""The smoke preset runs every rule and every figure, then the report, in a fresh directory."""

import shutil
import subprocess
import sys
import time

import pytest

pytestmark = [pytest.mark.liggghts, pytest.mark.slow]

#: the figures the smoke grid feeds: not Fig. 3 or 7 (one h_stop chain, one angle: Eq. 1 is
#: not applicable), Fig. 6 (h_stop against Gamma: one Gamma) or Fig. 10 (one Gamma > 0)
NOT_FED = ("fig03", "fig06", "fig07", "fig10")
FIGURES = [f"fig{n:02d}" for n in range(3, 14) if f"fig{n:02d}" not in NOT_FED]


def test_smoke_preset_runs_every_rule_and_the_report(root, tmp_path):
    shutil.copytree(root / "config", tmp_path / "config")
    def smk(*targets):
        return [sys.executable, "-m", "snakemake", "-s", str(root / "Snakefile"), "-d",
                str(tmp_path), "--cores", "2", *targets, "--config", "fidelity=smoke"]

    t0 = time.monotonic()
    out = subprocess.run(smk(), capture_output=True, text=True, timeout=900)
    elapsed = time.monotonic() - t0
    assert out.returncode == 0, out.stderr[-4000:]
    print(f"smoke preset: every rule in {elapsed:.0f} s")
    assert "granflow estimate" in out.stdout + out.stderr  # the cost banner at start
    for fig in FIGURES:
        for ext in ("png", "pdf"):
            assert (tmp_path / "results" / "figures" / f"{fig}.{ext}").stat().st_size > 0
    assert not any((tmp_path / "results" / "figures" / f"{fig}.png").exists()
                   for fig in NOT_FED)
    fits = (tmp_path / "results" / "tables" / "fits.csv").read_text()
    assert fits.startswith("parameter,condition,value,std,n_points,paper_value,rel_deviation")
    assert (tmp_path / "results" / "hstop" / "hstop.nc").exists()

    rep = subprocess.run(smk("report"), capture_output=True, text=True, timeout=600)
    assert rep.returncode == 0, rep.stderr[-4000:]
    for page in ("index.html", "fits.html", "runs.html", "cost.html"):
        assert (tmp_path / "results" / "report" / page).exists()
    cost = (tmp_path / "results" / "report" / "cost.html").read_text()
    assert "<td class='text'>hstop_step</td>" in cost  # the chains' benchmark files, unrolled
    # Snakemake's self-contained report is the user's command (no job starts Snakemake)
    user = smk("--report", "results/report/report.html", "all", "report")
    rep = subprocess.run(user, capture_output=True, text=True, timeout=600)
    assert rep.returncode == 0, rep.stderr[-4000:]
    html = (tmp_path / "results" / "report" / "report.html").read_text(errors="replace")
    assert len(html) > 10_000
