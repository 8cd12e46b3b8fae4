"""A study's files live under its study directory, the ladder's too, and no study takes the
reproduction's name (issue 37, class 2).

* ``study: reproduction`` with a grid of one's own wrote straight into the reproduction's
  ``results/`` with no warning: the name is refused (leaving ``study`` out is the
  reproduction);
* a ``study:`` in the user's config file reached the ladder's nested study, which died with
  "No rule to produce results/fits/fits.nc": the nested run is given the ladder's study and
  asked for its targets under that study's directory;
* the ladder wrote ``results/ladder`` whatever ``study`` said: it writes under its study's
  ``RESULTS``.
"""

from __future__ import annotations

import copy
import subprocess
import sys

import pytest
from helpers import ROOT, dry_run_jobs, resolve_config

from granflow.model import config as gconfig
from granflow.model import sweep
from granflow.studies import ladder

OWN = [{"id": "x", "regime": "gravity", "lambda_over_d": 3, "theta": 24, "N": [62500],
        "gamma": [0]}]


@pytest.mark.parametrize("over", [{}, {"grid": OWN, "rows": "all"}])
def test_a_study_may_not_take_the_reproductions_name(user, over):
    bad = {**copy.deepcopy(user), **over, "study": "reproduction"}
    with pytest.raises(gconfig.ConfigError) as exc:
        resolve_config(bad)
    assert "config key 'study' = 'reproduction': not allowed (" in str(exc.value)
    assert "left out, the reproduction" in str(exc.value)
    assert sweep.study_root(resolve_config(user)) == ("results", "logs")
    mine = resolve_config({**copy.deepcopy(user), **over, "study": "mine"})
    assert sweep.study_root(mine) == ("results/study~mine", "logs/study~mine")


def test_the_nested_study_keeps_the_ladders_study():
    r = ladder.rung("quick")
    cmd = ladder.study_command(r, 1, snakemake=["s"], snakefile="S", configfiles=["c"],
                               workdir="w", cores=2, study="mine")
    assert "study=mine" in cmd[cmd.index("--config"):cmd.index("--")]
    assert cmd[cmd.index("--") + 1:] == ["results/study~mine/tables/fits.csv",
                                          "results/study~mine/fits/fits.nc"]
    assert ladder.study_targets(ladder.rung("hstop-base20x100"), "mine") == [
        "results/study~mine/hstop/hstop.nc"]
    plain = ladder.study_command(r, 1, snakemake=["s"], snakefile="S", configfiles=["c"],
                                 workdir="w", cores=2)
    assert not [a for a in plain if a.startswith("study=")]
    assert ladder.nested_results(None) == "results"


def _smk(*args: str, timeout: int = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "snakemake", *args], capture_output=True,
                          text=True, timeout=timeout, check=False)


def test_a_study_in_the_config_file_reaches_the_nested_study(tmp_path):
    """The nested run of a ladder started with ``study: mine`` in its config file plans the
    targets the ladder asks of it (a dry run: it died with "No rule to produce")."""
    cfg = tmp_path / "mine.yaml"
    cfg.write_text((ROOT / "tests" / "data" / "tiny_config.yaml").read_text() + "study: mine\n")
    work = ladder.study_dir(tmp_path / "results" / "study~mine" / "ladder", "quick", 1)
    cmd = ladder.study_command(ladder.rung("quick"), 1, snakemake=[], snakefile=ROOT /
                               "Snakefile", configfiles=[cfg], workdir=work, cores=1,
                               study="mine")
    out = _smk("-n", *cmd)
    assert out.returncode == 0, (out.stdout + out.stderr)[-3000:]
    made = {j.get("output") for j in dry_run_jobs(out.stdout)}
    for target in ladder.study_targets(ladder.rung("quick"), "mine"):
        assert any(target in (m or "").split(", ") for m in made), target


def test_the_ladder_of_a_study_lives_under_its_study_directory(tmp_path):
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "config.yaml").write_text(
        (ROOT / "tests" / "data" / "tiny_config.yaml").read_text())
    out = _smk("-s", str(ROOT / "Snakefile"), "-d", str(tmp_path), "-n", "--cores", "1",
               "--config", "study=mine", "ladder={rungs: [quick], seeds: [1]}", "--", "ladder")
    assert out.returncode == 0, (out.stdout + out.stderr)[-3000:]
    jobs = [j for j in dry_run_jobs(out.stdout) if j["rule"].startswith("ladder")]
    assert {j["rule"] for j in jobs} == {"ladder_study", "ladder_table", "ladder"}
    paths = [p for j in jobs for key in ("output", "log", "benchmark") if key in j
             for p in j[key].split(", ")]
    assert "results/study~mine/ladder/quick/seed~1/fits.nc" in paths
    assert paths and all(p.startswith(("results/study~mine/", "logs/study~mine/"))
                         for p in paths), paths
