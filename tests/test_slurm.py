"""The workflow through a real one-node SLURM (tests/slurm/run_slurm_smoke.sh).

The script installs slurm-wlm and munge, starts munged, slurmctld and slurmd, runs a tiny
sweep (a 1-rank and a 2-rank MPI scene) with ``snakemake --profile profiles/slurm``, checks
the jobs in SLURM's own records and stops its daemons. It needs root and changes the machine
(packages, /etc/munge), so it runs only when asked: GRANFLOW_SLURM_TEST=1, or as root on CI
(CI=true, as .ci/run sets it).
"""

import os
import re
import subprocess
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parent / "slurm" / "run_slurm_smoke.sh"


def _skip_reason() -> str | None:
    asked = os.environ.get("GRANFLOW_SLURM_TEST") == "1"
    on_ci = os.environ.get("CI", "").lower() == "true"
    if not (asked or on_ci):
        return ("real-SLURM test: installs slurm-wlm/munge and starts daemons; runs with "
                "GRANFLOW_SLURM_TEST=1 or as root with CI=true")
    if os.geteuid() != 0:
        return "real-SLURM test needs root (apt-get, munged, slurmctld, slurmd)"
    return None


@pytest.mark.slow
@pytest.mark.liggghts
def test_smoke_workflow_runs_through_a_real_slurm():
    reason = _skip_reason()
    if reason:
        pytest.skip(reason)
    out = subprocess.run(["bash", str(SCRIPT)], capture_output=True, text=True, timeout=420)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-6000:]
    assert "PASS:" in out.stdout, text[-3000:]
    # the daemons it started are gone
    m = re.search(r"daemons stopped: pids ([0-9 ]+)", out.stdout)
    assert m, text[-3000:]
    alive = [pid for pid in m.group(1).split() if Path(f"/proc/{pid}").exists()]
    assert not alive, f"daemons still running: {alive}"
