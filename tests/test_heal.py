"""A damaged file of a finished study is named, moved aside and rebuilt by one `snakemake` run.

The verifiers and the verification record are checked on small files; each file kind is then
damaged in a copy of one finished tiny study (tests/data/heal_config.yaml: two scenes of 400
beads, one h_stop chain, one phase chain) and one `snakemake all phase` must finish the study
again: what was damaged rebuilt with the same data, every file not built from it byte-identical.
"""

from __future__ import annotations

import hashlib
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from granflow.run import heal

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
TARGETS = ("all", "phase")


# ---- the verifiers, on small files -------------------------------------------------------------
def _dataset(path: Path, names=("phi", "vx")) -> Path:
    xr.Dataset({n: ("z", np.arange(3.0)) for n in names}).to_netcdf(path)
    return path


def test_each_kind_passes_whole_and_fails_cut(tmp_path):
    nc = _dataset(tmp_path / "phase.nc", heal.NETCDF_VARIABLES["phase.nc"])
    js = tmp_path / "hstop.json"
    js.write_text(json.dumps({k: 1 for k in heal.JSON_KEYS["hstop.json"]}))
    page = tmp_path / "index.html"
    page.write_text("<!doctype html><html><body>x</body></html>\n")
    md = tmp_path / "headline.md"
    md.write_text("Made by commit `abc`.\n\n| law | value |\n")
    for path in (nc, js, page, md):
        heal.kind_of(path).check(path)  # whole: passes
        data = path.read_bytes()
        path.write_bytes(data[: len(data) // 2])
        with pytest.raises(heal.Damaged):
            heal.kind_of(path).check(path)


def test_a_dataset_without_a_declared_variable_is_damaged(tmp_path):
    nc = _dataset(tmp_path / "profiles.nc")
    with pytest.raises(heal.Damaged, match="without its variable"):
        heal.kind_of(nc).check(nc)


def test_heal_moves_aside_names_once_and_remembers_what_passed(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    good = Path("results/hstop/c/hstop.json")
    good.parent.mkdir(parents=True)
    good.write_text(json.dumps({k: 1 for k in heal.JSON_KEYS["hstop.json"]}))
    bad = Path("results/hstop/d/hstop.json")
    bad.parent.mkdir(parents=True)
    bad.write_text('{"status": ')
    lines: list[str] = []
    dry = heal.heal([good, bad], "logs/heal", move=False, say=lines.append)
    assert bad.exists() and [h.path for h in dry] == [str(bad)] and not dry[0].moved
    lines.clear()
    (found,) = heal.heal([good, bad], "logs/heal", say=lines.append)
    assert not bad.exists() and Path(found.aside).read_text() == '{"status": '
    assert len(lines) == 1 and lines[0].startswith(f"granflow heal: {bad}: not a JSON record")
    assert str(bad) in Path("logs/heal/heal.log").read_text()
    assert list(json.loads(Path("logs/heal/verified.json").read_text())) == [str(good)]
    # a file that passed is read again only once it changed
    checked = []
    monkeypatch.setattr(heal, "_json", lambda keys: checked.append)
    heal.heal([good], "logs/heal", say=lines.append)
    assert checked == []
    good.write_text(good.read_text() + " ")
    heal.heal([good], "logs/heal", say=lines.append)
    assert checked == [good]


# ---- the workflow, on one finished tiny study --------------------------------------------------
def _smk(workdir: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(SNAKEMAKE + ["-s", str(ROOT / "Snakefile"), "-d", str(workdir),
                                       "--cores", "2", *args],
                          capture_output=True, text=True, timeout=1200)


@pytest.fixture(scope="module")
def finished_study(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("heal")
    (workdir / "config").mkdir()
    shutil.copy(ROOT / "tests" / "data" / "heal_config.yaml", workdir / "config" / "config.yaml")
    out = _smk(workdir, *TARGETS)
    assert out.returncode == 0, (out.stdout + out.stderr)[-4000:]
    return workdir


@pytest.fixture
def study(finished_study, tmp_path):
    workdir = tmp_path / "w"
    shutil.copytree(finished_study, workdir, symlinks=True)
    return workdir


def _outputs(workdir: Path) -> dict[str, str]:
    """sha256 of every file the workflow wrote under results/ (not benchmarks)."""
    res = workdir / "results"
    return {str(p.relative_to(workdir)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(res.rglob("*")) if p.is_file() and "benchmarks" not in p.parts
            and not p.name.endswith(".lock")}


def _one(workdir: Path, pattern: str) -> str:
    (path,) = sorted((workdir / "results").glob(pattern))
    return str(path.relative_to(workdir))


#: what a damaged file rebuilds after it (regular expressions on paths under results/)
SWEEP_ON = [r"sweep/sweep\.nc", r"fits/", r"tables/", r"figures/fig(0[3-9]|1[0-3])\.",
            r"report/"]
HSTOP_ON = [r"hstop/hstop\.nc", r"fits/", r"tables/", r"figures/fig(0[13-9]|1[0-3])\.",
            r"report/"]
SCENE = "scenes/theta~24/*/*/*/*/seed~1"
CASES = {
    # kind: (the file damaged, how, what may change: the file and what is built from it)
    "profiles.nc": (f"{SCENE}/profiles.nc", "garbage",
                    [r"scenes/theta~24/.*/profiles\.nc"] + SWEEP_ON),
    "profiles.nc cut": (f"{SCENE}/profiles.nc", "cut",
                        [r"scenes/theta~24/.*/profiles\.nc"] + SWEEP_ON),
    "sweep.nc": ("sweep/sweep.nc", "cut", SWEEP_ON),
    "hstop.json": ("hstop/*/*/*/*/seed~1/hstop.json", "cut10", [r"hstop/.*/hstop\.json"]
                   + HSTOP_ON),
    "hstop.json deleted": ("hstop/*/*/*/*/seed~1/hstop.json", "delete",
                           [r"hstop/.*/hstop\.json"] + HSTOP_ON),
    "hstop step": ("hstop/*/*/*/*/seed~1/step~0.json", "cut10",
                   [r"hstop/.*/(step~0|hstop)\.json", r"hstop/.*/probe~0/"] + HSTOP_ON),
    "hstop.nc": ("hstop/hstop.nc", "cut", HSTOP_ON),
    "phase.nc": ("phase/phase.nc", "cut", [r"phase/phase\.nc", r"figures/fig01\."]),
    "phase.json": ("phase/*/*/*/*/phase.json", "cut10", [r"phase/", r"figures/fig01\."]),
    "fits.nc": ("fits/fits.nc", "garbage", SWEEP_ON[1:]),
    "fits.csv": ("tables/fits.csv", "cut", SWEEP_ON[1:]),
    "report page": ("report/fits.html", "cut", [r"report/"]),
    "headline page": ("report/headline.md", "cut", [r"report/"]),
    "thumbnail": ("report/fig05.png", "cut", [r"report/"]),
    "figure": ("figures/fig04.png", "cut", [r"figures/fig04\.", r"report/"]),
    "figure pdf": ("figures/fig04.pdf", "cut", [r"figures/fig04\.", r"report/"]),
}


def _damage(path: Path, how: str) -> None:
    data = path.read_bytes()
    if how == "garbage":
        path.write_bytes(b"not what it should be\n" * 20)
    elif how == "cut":
        path.write_bytes(data[:100])
    elif how == "cut10":
        path.write_bytes(data[:10])
    else:
        path.unlink()


def _untimed(value):
    if isinstance(value, dict):
        return {k: _untimed(v) for k, v in value.items()
                if k not in ("wall_seconds", "cpu_seconds", "core_seconds")}
    return [_untimed(v) for v in value] if isinstance(value, list) else value


def _same_data(a: Path, b: Path) -> None:
    """The same file, up to when and from which checkout a dataset was written."""
    if a.suffix == ".json":  # a redone probe's clock times differ, nothing else
        assert _untimed(json.loads(a.read_text())) == _untimed(json.loads(b.read_text()))
        return
    if a.suffix != ".nc":  # a page or a figure: whole again (heal.kind_of checks it)
        heal.kind_of(b).check(b)
        return
    with xr.open_dataset(a) as x, xr.open_dataset(b) as y:
        xr.testing.assert_equal(x.load(), y.load())
        drop = {"history", "source", "granflow_git_commit", "granflow_git_dirty", "date_created"}
        assert {k: v for k, v in x.attrs.items() if k not in drop} == \
            {k: v for k, v in y.attrs.items() if k not in drop}


def _check_healed(finished: Path, study: Path, damaged: str, rebuilt: list[str],
                  out: subprocess.CompletedProcess, deleted: bool = False) -> None:
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-4000:]
    assert "Traceback" not in text
    lines = [line for line in text.splitlines() if line.startswith("granflow heal: ")]
    if deleted:
        assert lines == []  # nothing damaged: a missing record is redone as a target
    else:
        assert len(lines) == 1 and lines[0].startswith(f"granflow heal: {damaged}: "), lines
        assert "1 rebuilt damaged files" in text and "0 unreadable files" in text
    assert not heal.heal(heal.study_files(study / "results", [], [], []), study / "x",
                         move=False, say=lambda _: None)
    before, after = _outputs(finished), _outputs(study)
    changed = {p for p in set(before) | set(after) if before.get(p) != after.get(p)}
    allowed = re.compile("results/(" + "|".join(rebuilt) + ")")
    assert all(allowed.match(p) for p in changed), sorted(changed)
    assert damaged in changed or before[damaged] == after[damaged]
    _same_data(finished / damaged, study / damaged)
    dry = _smk(study, "-n", *TARGETS)
    assert "Nothing to be done" in dry.stdout + dry.stderr, (dry.stdout + dry.stderr)[-3000:]


@pytest.mark.liggghts
@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_a_damaged_file_heals_in_one_run(finished_study, study, case):
    pattern, how, rebuilt = CASES[case]
    damaged = _one(study, pattern)
    _damage(study / damaged, how)
    out = _smk(study, *TARGETS)
    _check_healed(finished_study, study, damaged, rebuilt, out, deleted=how == "delete")


@pytest.mark.liggghts
@pytest.mark.slow
@pytest.mark.parametrize("how", ["cut", "delete"])
def test_a_damaged_kept_dump_redoes_its_run_in_one_run(finished_study, study, how):
    manifest = _one(study, f"{SCENE}/run/manifest.json")
    kept = json.loads((study / manifest).read_text())["reduced_segments"]
    dump = study / Path(manifest).parent / f"seg{kept[-1]:04d}.bin"
    _damage(dump, how)
    out = _smk(study, *TARGETS)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-4000:]
    (line,) = [ln for ln in text.splitlines() if ln.startswith("granflow heal: ")]
    assert line.startswith(f"granflow heal: {manifest}: ") and str(dump.relative_to(study)) in line
    assert re.search(r"^\s*simulate\s+1$", text, re.M), text[-3000:]
    assert "1 rebuilt damaged files" in text
    scene = str(Path(manifest).parent.parent.relative_to("results"))
    _check_healed(finished_study, study, manifest.replace("run/manifest.json", "profiles.nc"),
                  [re.escape(scene) + r"/", r"figures/fig02\."] + SWEEP_ON,
                  subprocess.CompletedProcess([], 0, "", ""), deleted=True)
    assert dump.is_file()


@pytest.mark.liggghts
@pytest.mark.slow
def test_a_lost_run_is_redone_never_passed(finished_study, study):
    """profiles.nc damaged and its run's dumps gone: the run itself is redone."""
    profiles = _one(study, f"{SCENE}/profiles.nc")
    run = study / Path(profiles).parent / "run"
    _damage(study / profiles, "garbage")
    for dump in run.glob("seg*.bin"):
        dump.unlink()
    out = _smk(study, *TARGETS)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-4000:]
    lines = [ln for ln in text.splitlines() if ln.startswith("granflow heal: ")]
    assert len(lines) == 2 and "the run is redone" in lines[0] and profiles in lines[1]
    assert re.search(r"^\s*simulate\s+1$", text, re.M)
    assert "2 rebuilt damaged files" in text
    _same_data(finished_study / profiles, study / profiles)
