"""Every file a command reads is a regular readable file and every file it writes is
writable, checked before the first is opened (issue 37; granflow.core.files).

* a named pipe, a device or a directory given as an input is refused at once, naming the
  path: ``granflow estimate`` on a FIFO blocked until something wrote to it;
* ``granflow headline --readme`` with a missing, read-only or marker-less README rewrote
  ``docs/fig*.png`` and the headline page first, then failed: now nothing is written;
* a fits.csv with the wrong columns wrote an empty table with rc 0: now it is refused naming
  the missing columns;
* a malformed ``--config-override`` printed the raw YAML parser error: now it names the
  override and shows its text.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT
from matplotlib import image

from granflow import cli
from granflow.analysis.fit_table import COLUMNS
from granflow.core import files
from granflow.engine.dump import format_snapshot

BOX = [[0, 0.048], [0, 0.048], [-0.006, 0.072]]


def _run(args, capsys):
    code = cli.main(args)
    return code, capsys.readouterr().err.strip()


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


# ---- the helper ---------------------------------------------------------------------------
@pytest.mark.parametrize("make, message", [
    (lambda p: p, "{p}: no such file"),
    (lambda p: (p.mkdir(), p)[1], "{p} is not a regular file (a directory)"),
    (_fifo, "{p} is not a regular file (a named pipe)"),
])
def test_an_input_must_be_a_regular_file(tmp_path, make, message):
    path = make(tmp_path / "in.yaml")
    with pytest.raises(ValueError) as exc:
        files.require_readable(path)
    assert str(exc.value).startswith(message.format(p=path)), exc.value


def test_a_device_is_no_input_and_a_file_is(tmp_path):
    with pytest.raises(ValueError, match=r"^/dev/null is not a regular file \(a character "
                                         r"device\)"):
        files.require_readable("/dev/null")
    good = tmp_path / "in.yaml"
    good.write_text("a: 1\n")
    assert files.require_readable(good) == good
    with pytest.raises(ValueError, match="no such file"):
        files.require_readable(good / "below")        # a file is no directory


def test_an_output_must_be_writable(tmp_path):
    out = tmp_path / "new" / "deeper" / "out.nc"      # the writer makes the directories
    assert files.require_writable(out) == out
    with pytest.raises(ValueError, match=r"-o .*out.nc: no directory .*deeper$"):
        files.require_writable(out, "-o", make_parents=False)
    (tmp_path / "d").mkdir()
    with pytest.raises(ValueError, match=r"d is a directory: give the file to write"):
        files.require_writable(tmp_path / "d")
    with pytest.raises(ValueError, match=r"p is not a regular file \(a named pipe\)"):
        files.require_writable(_fifo(tmp_path / "p"))
    ro = tmp_path / "ro.md"
    ro.write_text("x")
    ro.chmod(0o444)
    with pytest.raises(ValueError, match=r"ro.md is read-only"):
        files.require_writable(ro)
    plain = tmp_path / "plain"
    plain.write_text("x")
    with pytest.raises(ValueError, match=r"plain is a regular file, not a directory$"):
        files.require_writable(plain / "out.nc")
    with pytest.raises(ValueError, match=r"plain is a regular file, not a directory: give the "
                                         r"directory"):
        files.require_writable(plain, directory=True)
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        with pytest.raises(ValueError, match=r"the directory .*locked is read-only"):
            files.require_writable(locked / "out.nc")
    finally:
        locked.chmod(0o755)


# ---- every command: a FIFO, a device or a directory refused at once, naming the path ----
def test_estimate_on_a_fifo_is_refused_at_once(tmp_path):
    """In a subprocess: blocking would hang the test, not fail it."""
    fifo = _fifo(tmp_path / "cfg.yaml")
    res = subprocess.run([sys.executable, "-m", "granflow.cli", "estimate", str(fifo)],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip() == (f"granflow estimate: {fifo} is not a regular file (a named "
                                  "pipe): give a file to read")


@pytest.mark.parametrize("kind", ["fifo", "directory", "device"])
@pytest.mark.parametrize("command", ["estimate", "scene"])
def test_a_config_that_is_no_file_is_refused(tmp_path, capsys, command, kind):
    path = {"fifo": lambda: _fifo(tmp_path / "cfg.yaml"), "directory": lambda: tmp_path,
            "device": lambda: Path("/dev/null")}[kind]()
    code, err = _run([command, str(path)] + (["--list"] if command == "scene" else []),
                     capsys)
    assert code == 2 and len(err.splitlines()) == 1
    assert f"granflow {command}: {path} is not a regular file (" in err


def _dump(path: Path) -> Path:
    rng = np.random.default_rng(3)
    n = 30
    cols = {"type": np.r_[np.full(5, 2), np.ones(n - 5)], "x": rng.random(n) * 0.048,
            "y": rng.random(n) * 0.048, "z": 0.009 + rng.random(n) * 0.03,
            "vx": rng.random(n), "vy": rng.random(n) - 0.5, "vz": rng.random(n) - 0.5,
            "radius": np.r_[np.full(5, 0.009), np.full(n - 5, 0.003)]}
    path.write_text(format_snapshot(0, cols, BOX) + format_snapshot(10, cols, BOX))
    return path


def test_reduce_refuses_a_dump_or_contacts_that_is_no_file(tmp_path, capsys):
    dump = _dump(tmp_path / "seg0001.dump")
    fifo = _fifo(tmp_path / "seg0002.dump")
    for args in ([str(fifo)], [str(dump), "--contacts", str(fifo)], [str(tmp_path)]):
        code, err = _run(["reduce", *args, "-o", str(tmp_path / "p.nc")], capsys)
        assert code == 2 and "is not a regular file (" in err, err
    assert not (tmp_path / "p.nc").exists()


def _run_dir(results: Path, scene: str, dump_name: str) -> Path:
    run = results / "scenes" / scene / "run"
    run.mkdir(parents=True)
    (run / "manifest.json").write_text(
        '{"segments": [{"index": 1, "kept": "all", "atom_dump": "%s"}]}' % dump_name)
    return run


def test_fig02_and_vtk_refuse_a_kept_dump_that_is_a_fifo(tmp_path, capsys):
    scene = "theta~20/N~9/gamma~4.26/dl~0.333"
    run = _run_dir(tmp_path / "results", scene, "seg0001.dump")
    fifo = _fifo(run / "seg0001.dump")
    for command in ("fig02", "vtk"):
        code, err = _run([command, scene, "--results", str(tmp_path / "results"), "-o",
                          str(tmp_path / ("f.png" if command == "fig02" else "vtk"))], capsys)
        assert code == 2 and f"{fifo} is not a regular file (a named pipe)" in err, err
    assert not list(tmp_path.glob("f.*")) and not (tmp_path / "vtk").exists()


def test_plot_refuses_a_profiles_fifo(tmp_path, capsys):
    scene = "theta~24/N~12500/gamma~0/dl~0.333"
    nc = tmp_path / "scenes" / scene / "profiles.nc"
    nc.parent.mkdir(parents=True)
    _fifo(nc)
    code, err = _run(["plot", scene, "--results", str(tmp_path)], capsys)
    assert code == 2 and f"{nc} is not a regular file (a named pipe)" in err


# ---- headline: the columns of fits.csv, and nothing written before every check ----------
def _results(tmp_path: Path, header=COLUMNS) -> Path:
    results = tmp_path / "results"
    (results / "figures").mkdir(parents=True)
    (results / "tables").mkdir()
    image.imsave(results / "figures" / "fig03.png", np.zeros((100, 200, 3)))
    (results / "tables" / "fits.csv").write_text(",".join(header) + "\n")
    return results


def _docs(tmp_path: Path) -> Path:
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "fig03.png").write_bytes(b"old thumbnail")
    (docs / "headline.md").write_text("old page\n")
    return docs


def _unchanged(docs: Path) -> bool:
    return (docs / "fig03.png").read_bytes() == b"old thumbnail" and \
        (docs / "headline.md").read_text() == "old page\n"


def test_headline_refuses_fits_csv_with_the_wrong_columns(tmp_path, capsys):
    results = _results(tmp_path, header=("law", "parameter", "verdict"))
    docs = _docs(tmp_path)
    code, err = _run(["headline", "--results", str(results), "--out", str(docs)], capsys)
    assert code == 2 and len(err.splitlines()) == 1
    assert "fits.csv: no column(s) condition, value, std, paper_value, status" in err
    assert _unchanged(docs)


def test_headline_refuses_a_column_named_twice(tmp_path, capsys):
    results = _results(tmp_path, header=(*COLUMNS, "value"))
    code, err = _run(["headline", "--results", str(results), "--out",
                      str(_docs(tmp_path))], capsys)
    assert code == 2 and "fits.csv: column(s) value named twice in the header" in err


def test_headline_writes_with_good_inputs(tmp_path, capsys):
    """The control: the same results and docs with a good README are written."""
    results, docs = _results(tmp_path), _docs(tmp_path)
    readme = tmp_path / "README.md"
    readme.write_text(f"a\n{cli.HEADLINE_BEGIN}\nold\n{cli.HEADLINE_END}\nb\n")
    code, err = _run(["headline", "--results", str(results), "--out", str(docs),
                      "--readme", str(readme)], capsys)
    assert code == 0, err
    assert not _unchanged(docs) and "old" not in readme.read_text()


@pytest.mark.parametrize("case, message", [
    ("missing", "--readme {readme}: no such file"),
    ("read-only", "--readme {readme} is read-only"),
    ("no markers", "{readme}: no <!-- headline:begin --> ... <!-- headline:end --> markers"),
    ("fifo", "--readme {readme} is not a regular file (a named pipe)"),
])
def test_headline_with_a_bad_readme_writes_nothing(tmp_path, capsys, case, message):
    results, docs = _results(tmp_path), _docs(tmp_path)
    readme = tmp_path / "README.md"
    if case == "read-only":
        readme.write_text(f"a\n{cli.HEADLINE_BEGIN}\nold\n{cli.HEADLINE_END}\nb\n")
        readme.chmod(0o444)
    elif case == "no markers":
        readme.write_text("a README without markers\n")
    elif case == "fifo":
        _fifo(readme)
    code, err = _run(["headline", "--results", str(results), "--out", str(docs),
                      "--readme", str(readme)], capsys)
    assert code == 2 and message.format(readme=readme) in err, err
    assert _unchanged(docs)


def test_headline_with_a_read_only_page_writes_no_figure(tmp_path, capsys):
    results, docs = _results(tmp_path), _docs(tmp_path)
    (docs / "headline.md").chmod(0o444)
    code, err = _run(["headline", "--results", str(results), "--out", str(docs)], capsys)
    assert code == 2 and f"{docs / 'headline.md'} is read-only" in err
    assert _unchanged(docs)


# ---- the other commands' outputs, checked before the first is written --------------------
def test_scene_checks_every_file_it_writes_first(tmp_path, capsys):
    out = tmp_path / "s"
    out.mkdir()
    (out / "seg0001.in").write_text("old\n")
    (out / "seg0001.in").chmod(0o444)
    code, err = _run(["scene", str(ROOT / "config/config.yaml"),
                      "theta~24/N~12500/gamma~0/dl~0.333", "-o", str(out)], capsys)
    assert code == 2 and f"{out / 'seg0001.in'} is read-only" in err
    assert sorted(p.name for p in out.iterdir()) == ["seg0001.in"]


def test_reduce_refuses_a_read_only_output(tmp_path, capsys):
    out = tmp_path / "p.nc"
    out.write_bytes(b"old")
    out.chmod(0o444)
    code, err = _run(["reduce", str(_dump(tmp_path / "seg0001.dump")), "-o", str(out)], capsys)
    assert code == 2 and f"-o {out} is read-only" in err and out.read_bytes() == b"old"


def test_fig02_checks_its_png_and_pdf_first(tmp_path, capsys):
    scene = "theta~20/N~9/gamma~4.26/dl~0.333"
    _run_dir(tmp_path / "results", scene, "seg0001.dump")
    pdf = tmp_path / "f.pdf"
    pdf.write_bytes(b"old")
    pdf.chmod(0o444)
    code, err = _run(["fig02", scene, "--results", str(tmp_path / "results"), "-o",
                      str(tmp_path / "f.png")], capsys)
    assert code == 2 and f"-o {pdf} is read-only" in err
    assert not (tmp_path / "f.png").exists()


# ---- a malformed --config-override names itself ------------------------------------------
@pytest.mark.parametrize("text, key", [("timing={dt: 1e-4", "timing"),
                                       ("timing.dt=[1", "timing.dt")])
def test_a_malformed_override_names_itself(capsys, text, key):
    code, err = _run(["estimate", str(ROOT / "config" / "config.yaml"), "--config-override",
                      text], capsys)
    assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith(f"granflow estimate: --config-override {text!r}: the value of "
                          f"config key '{key}' is not valid YAML (expected ")


def test_vtk_checks_the_snapshots_it_may_write_again(tmp_path, capsys):
    scene = "theta~20/N~9/gamma~4.26/dl~0.333"
    _run_dir(tmp_path / "results", scene, "seg0001.dump")
    out = tmp_path / "vtk"
    out.mkdir()
    old = out / "snap_0000000010.vtk"
    old.write_text("old\n")
    old.chmod(0o444)
    code, err = _run(["vtk", scene, "--results", str(tmp_path / "results"), "--all", "-o",
                      str(out)], capsys)
    assert code == 2 and f"-o {old} is read-only" in err and old.read_text() == "old\n"


# ---- the page commands' inputs, and the dump's header and ids (issue 37) ----------------
@pytest.mark.parametrize("action, name", [("figure", "profiles.nc"), ("page", "provenance.json")])
def test_vibration_refuses_a_stored_file_that_is_a_fifo(tmp_path, capsys, action, name):
    for stored in ("fits_per_seed.csv", "provenance.json", "profiles.nc"):
        (tmp_path / stored).write_text("x")
    (tmp_path / name).unlink()
    fifo = _fifo(tmp_path / name)
    code, err = _run(["vibration", action, str(tmp_path), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and f"{fifo} is not a regular file (a named pipe)" in err, err


def test_vibration_store_refuses_a_missing_study_first(tmp_path, capsys):
    code, err = _run(["vibration", "store", str(tmp_path / "data"), "--moving",
                      str(tmp_path / "m"), "--still", str(tmp_path / "s")], capsys)
    assert code == 2 and f"{tmp_path / 'm' / 'fits' / 'fits.nc'}: no such file" in err
    assert not (tmp_path / "data").exists()


def test_manual_datasets_refuses_a_dataset_that_is_a_fifo(tmp_path, capsys):
    (tmp_path / "sweep").mkdir()
    fifo = _fifo(tmp_path / "sweep" / "sweep.nc")
    code, err = _run(["manual", "datasets", "--results", str(tmp_path)], capsys)
    assert code == 2 and f"{fifo} is not a regular file (a named pipe)" in err, err


def _atoms(ids) -> str:
    n = len(ids)
    rng = np.random.default_rng(5)
    return format_snapshot(0, {"id": np.asarray(ids, float), "type": np.ones(n),
                               "x": rng.random(n) * 0.04, "y": rng.random(n) * 0.04,
                               "z": 0.01 + rng.random(n) * 0.02, "vx": rng.random(n),
                               "vy": rng.random(n), "vz": rng.random(n),
                               "radius": np.full(n, 0.003)}, BOX)


@pytest.mark.parametrize("text, message", [
    (_atoms([1, 2, 3, 3, 5]), r"a.dump:\d+: atom id 3 appears 2 times in one snapshot"),
    (_atoms([1, 2, 0, 4]), r"a.dump:\d+: atom row 3: id = 0.0; an atom id is an integer >= 1"),
    (_atoms([1, 2, 2.5, 4]), r"atom row 3: id = 2.5"),
    (_atoms([1, 2]).replace("ITEM: ATOMS", "ITEM: ENTRIES"),
     r"a.dump:\d+: expected 'ITEM: ATOMS \.\.\.' after NUMBER OF ATOMS, found 'ITEM: ENTRIES id"),
    (_atoms([1, 2]).replace("ITEM: ATOMS id", "ITEM: BOX BOUNDS pp pp fm\nITEM: ATOMS id"),
     r"expected 'ITEM: ATOMS \.\.\.' after NUMBER OF ATOMS, found 'ITEM: BOX BOUNDS"),
])
def test_a_dump_header_and_its_ids_are_checked_before_use(tmp_path, capsys, text, message):
    from granflow.engine.dump import DumpFormatError, read_snapshots

    dump = tmp_path / "a.dump"
    dump.write_text(text)
    with pytest.raises(DumpFormatError, match=message):
        read_snapshots(dump)
    code, err = _run(["reduce", str(dump), "-o", str(tmp_path / "p.nc")], capsys)
    assert code == 2 and len(err.splitlines()) == 1 and "a.dump" in err
    assert not (tmp_path / "p.nc").exists()


def test_binary_dump_ids_are_checked(tmp_path):
    from granflow.engine.dump import ATOM_COLUMNS, DumpFormatError, binary_snapshot, read_snapshots

    cols = {c: np.ones(3) for c in ATOM_COLUMNS}
    cols["id"] = np.array([4.0, 7.0, 4.0])
    (tmp_path / "a.bin").write_bytes(binary_snapshot(0, cols, BOX))
    with pytest.raises(DumpFormatError, match=r"a.bin: timestep 0: atom id 4 appears 2 times"):
        read_snapshots(tmp_path / "a.bin")
    cols["id"] = np.array([4.0, 7.0, 5.0])
    (tmp_path / "a.bin").write_bytes(binary_snapshot(0, cols, BOX))
    assert read_snapshots(tmp_path / "a.bin")[0]["id"].tolist() == [4.0, 7.0, 5.0]
