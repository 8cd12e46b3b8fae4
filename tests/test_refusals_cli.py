"""``granflow reduce`` and the other commands refuse bad input in one line.

The rule: a bad file, option or config gives exit code 2 and one line on stderr naming the
file (or option, or key), the value and what is allowed; no Python traceback (``--debug``
shows one); nothing is written, and no ``.part`` is left. ``reduce`` applies the workflow's
checks to its inputs (whole snapshots, finite numbers, radii > 0, a bounded z range) before
it opens its output, and never writes over an input.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from granflow import cli
from granflow.engine.dump import CONTACT_COLUMNS, format_snapshot

BOX = [[0, 0.048], [0, 0.048], [-0.006, 0.072]]


def _atoms(n=30, **change):
    rng = np.random.default_rng(3)
    cols = {"type": np.r_[np.full(5, 2), np.ones(n - 5)], "x": rng.random(n) * 0.048,
            "y": rng.random(n) * 0.048, "z": 0.009 + rng.random(n) * 0.03,
            "vx": rng.random(n), "vy": rng.random(n) - 0.5, "vz": rng.random(n) - 0.5,
            "radius": np.r_[np.full(5, 0.009), np.full(n - 5, 0.003)]}
    for key, (row, value) in change.items():
        cols[key] = cols[key].copy()
        cols[key][row] = value
    return cols


def _write(path, snaps, local=False):
    path.write_text("".join(format_snapshot(t, c, BOX, local=local) for t, c in snaps))
    return path


def _contacts(**change):
    rng = np.random.default_rng(4)
    cols = {name: rng.random(6) for name in CONTACT_COLUMNS}
    cols["id1"], cols["id2"], cols["periodic"] = np.arange(6) + 1, np.arange(6) + 7, np.zeros(6)
    for key, (row, value) in change.items():
        cols[key][row] = value
    return {f"c_cpl[{i + 1}]": cols[name] for i, name in enumerate(CONTACT_COLUMNS)}


def _run(args, capsys):
    code = cli.main(args)
    err = capsys.readouterr().err.strip()
    return code, err


def _good(tmp_path):
    return _write(tmp_path / "seg0001.dump", [(0, _atoms()), (10, _atoms())])


def test_good_dump_reduces(tmp_path, capsys):
    dump = _good(tmp_path)
    contacts = _write(tmp_path / "seg0001.contacts", [(0, _contacts()), (10, _contacts())],
                      local=True)
    code, err = _run(["reduce", str(dump), "-o", str(tmp_path / "p.nc"), "--bed-type", "2",
                      "--contacts", str(contacts), "--n-bed", "5",
                      "--bed-diameter", "0.018"], capsys)
    assert code == 0, err
    assert (tmp_path / "p.nc").exists()


def _bad_dump(tmp_path, case):
    p = tmp_path / "bad.dump"
    good = format_snapshot(0, _atoms(), BOX)
    if case == "empty":
        p.write_text("")
    elif case == "whitespace":
        p.write_text("  \n\t\n")
    elif case in ("radius", "vx", "type"):
        cols = _atoms()
        del cols[case]
        _write(p, [(0, cols)])
    elif case == "zero atoms":
        p.write_text(format_snapshot(0, {k: v[:0] for k, v in _atoms().items()}, BOX))
    elif case == "negative atoms":
        p.write_text(good.replace("NUMBER OF ATOMS\n30\n", "NUMBER OF ATOMS\n-3\n"))
    elif case == "cut mid-number":
        p.write_text(good[:-4])
    else:
        key, value = {"z 1e9": ("z", 1e9), "nan z": ("z", np.nan), "nan radius":
                      ("radius", np.nan), "inf vx": ("vx", np.inf), "radius 0": ("radius", 0.0),
                      "negative radius": ("radius", -0.003)}[case]
        _write(p, [(0, _atoms(**{key: (7, value)}))])
    return p


@pytest.mark.parametrize("case, message", [
    ("empty", r"bad.dump: empty file"),
    ("whitespace", r"bad.dump: no snapshot \(the file is blank\)"),
    ("radius", r"bad.dump: snapshot at timestep 0 has no column\(s\) \['radius'\]"),
    ("vx", r"bad.dump: snapshot at timestep 0 has no column\(s\) \['vx'\]"),
    ("type", r"bad.dump: snapshot at timestep 0 has no column\(s\) \['type'\]"),
    ("zero atoms", r"bad.dump: snapshot at timestep 0 holds 0 atoms"),
    ("negative atoms", r"bad.dump: line \d+: a malformed snapshot header"),
    ("cut mid-number", r"bad.dump: the last line is cut"),
    ("z 1e9", r"z spans .* 1e\+09 m: .* bins of .* more than the 100000 allowed"),
    ("nan z", r"bad.dump: snapshot at timestep 0, atom row 8: z = nan; every value must be "
              r"finite"),
    ("nan radius", r"bad.dump: .*radius = nan"),
    ("inf vx", r"bad.dump: .*vx = inf; every value must be finite"),
    ("radius 0", r"bad.dump: .*radius = 0.0; a radius must be > 0 m"),
    ("negative radius", r"bad.dump: .*radius = -0.003; a radius must be > 0 m"),
])
def test_bad_dump_refused_in_one_line(tmp_path, capsys, case, message):
    dump = _bad_dump(tmp_path, case)
    out = tmp_path / "p.nc"
    code, err = _run(["reduce", str(dump), "-o", str(out), "--bed-type", "2"], capsys)
    assert code == 2
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith("granflow reduce: ")
    assert re.search(message, err), err
    assert not out.exists() and not list(tmp_path.glob("*.part"))


def test_nan_contact_force_refused(tmp_path, capsys):
    dump = _good(tmp_path)
    contacts = _write(tmp_path / "c.contacts", [(0, _contacts(fx=(2, np.nan)))], local=True)
    code, err = _run(["reduce", str(dump), "-o", str(tmp_path / "p.nc"), "--contacts",
                      str(contacts)], capsys)
    assert code == 2 and "c.contacts: snapshot at timestep 0, entry 3: fx = nan" in err


@pytest.mark.parametrize("option, value, allowed", [
    ("--width", "nan", "a finite number > 0"), ("--width", "inf", "a finite number > 0"),
    ("--width", "0", "a finite number > 0"), ("--z0", "nan", "a finite number"),
    ("--z0", "inf", "a finite number"), ("--density", "-2500", "a finite number > 0"),
    ("--dt", "0", "a finite number > 0"), ("--bed-diameter", "-1", "a finite number > 0"),
    ("--n-bed", "-1", "an integer >= 0"), ("--bed-type", "x", "an integer >= 1"),
])
def test_bad_option_refused_in_one_line(tmp_path, capsys, option, value, allowed):
    dump = _good(tmp_path)
    with pytest.raises(SystemExit) as exc:
        cli.main(["reduce", str(dump), "-o", str(tmp_path / "p.nc"), option, value])
    err = capsys.readouterr().err.strip()
    assert exc.value.code == 2 and len(err.splitlines()) == 1
    assert f"argument {option}: '{value}': must be {allowed}" in err


def test_tiny_width_refused_with_the_bin_count(tmp_path, capsys):
    code, err = _run(["reduce", str(_good(tmp_path)), "-o", str(tmp_path / "p.nc"),
                      "--width", "1e-12"], capsys)
    assert code == 2 and "bins of 1e-12 m, more than the 100000 allowed" in err


def test_output_that_is_an_input_refused_and_input_kept(tmp_path, capsys):
    dump = _good(tmp_path)
    before = dump.read_bytes()
    for out in (str(dump), str(tmp_path / "." / dump.name)):
        code, err = _run(["reduce", str(dump), "-o", out], capsys)
        assert code == 2 and "is also an input: the output must be a new file" in err
    contacts = _write(tmp_path / "c.contacts", [(0, _contacts())], local=True)
    code, err = _run(["reduce", str(dump), "--contacts", str(contacts), "-o", str(contacts)],
                     capsys)
    assert code == 2 and "is also an input" in err
    assert dump.read_bytes() == before


def test_output_a_directory_refused(tmp_path, capsys):
    (tmp_path / "out").mkdir()
    code, err = _run(["reduce", str(_good(tmp_path)), "-o", str(tmp_path / "out")], capsys)
    assert code == 2 and "is a directory" in err and not list(tmp_path.glob("*.part"))


def test_full_disk_names_the_file_and_leaves_no_part(tmp_path, capsys):
    mnt = tmp_path / "tmpfs"
    mnt.mkdir()
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)],
                         capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs to fill ({res.stderr.strip() or 'not root'})")
    try:
        (mnt / "filler").write_bytes(b"\0" * (60 * 1024))
        out = mnt / "p.nc"
        code, err = _run(["reduce", str(_good(tmp_path)), "-o", str(out)], capsys)
        assert code == 2 and len(err.splitlines()) == 1, err
        assert f"cannot write {out}: the disk is full" in err
        assert not out.exists() and not list(mnt.glob("*.part"))
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def test_debug_shows_the_traceback(tmp_path):
    with pytest.raises(ValueError, match="is also an input"):
        cli.main(["--debug", "reduce", str(_good(tmp_path)), "-o", str(_good(tmp_path))])


# ---- estimate and scene: config errors in one line ---------------------------------------
@pytest.mark.parametrize("text, message", [
    ("fidelity: smoke\ntiming: {dt: 1.0e-4\n", r"cfg.yaml line \d+: "),
    ("- fidelity: smoke\n", "the top level must be a mapping of keys, not a list"),
    ("fidelity: smoke\ntiming: {dt: 1.0e-4, max_time: .inf}\n",
     r"'timing.max_time' = inf: must be a finite number"),
    ("fidelity: smoke\ntiming: {dt: 1.0e-4, settle_time: .nan}\n",
     r"'timing.settle_time' = nan: must be a finite number"),
    ("fidelity: smoke\nseed: 1\nseed: 2\n", r"key 'seed' is given twice"),
])
@pytest.mark.parametrize("command", ["estimate", "scene"])
def test_config_errors_in_one_line(root, tmp_path, capsys, command, text, message):
    shutil.copytree(root / "config" / "presets", tmp_path / "presets")
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(text)
    code, err = _run([command, str(cfg)] + (["--list"] if command == "scene" else []), capsys)
    assert code == 2 and "Traceback" not in err
    assert err.startswith(f"granflow {command}: ")
    assert re.search(message, err), err


def test_estimate_override_inf_refused(root, capsys):
    code, err = _run(["estimate", str(root / "config" / "config.yaml"), "--config-override",
                      "timing.average_time=.inf"], capsys)
    assert code == 2 and "'timing.average_time' = inf: must be a finite number" in err


# ---- reduce trusts nothing: the output, every header field, column and bound ------------
def test_output_that_is_not_a_regular_file_refused(tmp_path, capsys):
    import os

    pipe = tmp_path / "p.nc"
    os.mkfifo(pipe)  # a named pipe stands for every non-regular file (a character device)
    code, err = _run(["reduce", str(_good(tmp_path)), "-o", str(pipe)], capsys)
    assert code == 2 and f"-o {pipe} is not a regular file (a named pipe)" in err
    assert pipe.is_fifo() and not list(tmp_path.glob("*.part"))
    code, err = _run(["reduce", str(_good(tmp_path)), "-o", str(tmp_path / "no" / "p.nc")],
                     capsys)
    assert code == 2 and f"no directory {tmp_path / 'no'}" in err


def _boxed(path, box, local=False, cols=None):
    path.write_text(format_snapshot(0, cols if cols is not None else _atoms(), box,
                                    local=local))
    return path


@pytest.mark.parametrize("box, message", [
    ([[0, float("nan")], [0, 0.048], [-0.006, 0.072]], r"box bounds x = 0.0 nan"),
    ([[0, 0.048], [0.048, 0], [-0.006, 0.072]], r"box bounds y = 0.048 0.0"),
    ([[0, 0.048], [0, 0.048], [0.072, 0.072]], r"box bounds z = 0.072 0.072"),
    ([[0, float("inf")], [0, 0.048], [-0.006, 0.072]], r"box bounds x = 0.0 inf"),
])
def test_box_bounds_finite_and_ordered(tmp_path, capsys, box, message):
    dump = _boxed(tmp_path / "b.dump", box)
    out = tmp_path / "p.nc"
    code, err = _run(["reduce", str(dump), "-o", str(out)], capsys)
    assert code == 2 and len(err.splitlines()) == 1, err
    assert re.search(r"b.dump: snapshot at timestep 0: " + message + r"; must be finite, "
                     r"low < high", err), err
    assert not out.exists()


@pytest.mark.parametrize("change, message", [
    ({"box": [[0, float("nan")], [0, 0.048], [-0.006, 0.072]]}, r"box bounds x = 0.0 nan"),
    ({"id1": (2, 0)}, r"entry 3: id1 = 0.0; an atom id is an integer >= 1"),
    ({"id2": (1, -4)}, r"entry 2: id2 = -4.0; an atom id is an integer >= 1"),
])
def test_contact_header_and_ids_checked(tmp_path, capsys, change, message):
    box = change.pop("box", BOX)
    contacts = tmp_path / "c.contacts"
    contacts.write_text(format_snapshot(0, _contacts(**change), box, local=True))
    code, err = _run(["reduce", str(_good(tmp_path)), "-o", str(tmp_path / "p.nc"),
                      "--contacts", str(contacts)], capsys)
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "c.contacts: snapshot at timestep 0" in err and re.search(message, err), err


def test_contacts_with_bed_atoms_need_the_bed_diameter(tmp_path, capsys):
    contacts = _write(tmp_path / "c.contacts", [(0, _contacts())], local=True)
    code, err = _run(["reduce", str(_good(tmp_path)), "-o", str(tmp_path / "p.nc"),
                      "--contacts", str(contacts), "--n-bed", "5"], capsys)
    assert code == 2 and "--n-bed 5 counts bed atoms in the contacts of" in err
    assert "c.contacts: give their diameter with --bed-diameter" in err


# ---- one line where a message suffices ---------------------------------------------------
def test_ctrl_c_is_one_line(tmp_path, capsys, monkeypatch):
    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_cmd_reduce", interrupted)
    monkeypatch.setattr(cli.verify, "check_reduce_inputs", interrupted)
    code = cli.main(["reduce", str(_good(tmp_path)), "-o", str(tmp_path / "p.nc")])
    err = capsys.readouterr().err.strip()
    assert code == 130 and err == "granflow reduce: interrupted (Ctrl-C)"


def test_a_corrupt_netcdf_is_named(tmp_path, capsys):
    scene = "theta~24/N~12500/gamma~0/dl~0.333"
    nc = tmp_path / "scenes" / scene / "profiles.nc"
    nc.parent.mkdir(parents=True)
    nc.write_bytes(b"CDF\x01garbage" * 10)
    code, err = _run(["plot", scene, "--results", str(tmp_path)], capsys)
    assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err
    assert f"{nc}: not a readable netCDF file" in err


def test_reversed_readme_markers_are_named(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"a\n{cli.HEADLINE_END}\nold\n{cli.HEADLINE_BEGIN}\nb\n")
    with pytest.raises(ValueError, match=r"README.md: <!-- headline:end --> stands before "
                                         r"<!-- headline:begin -->"):
        cli.set_headline(readme, "new")
    readme.write_text(f"a\n{cli.HEADLINE_BEGIN}\nold\n{cli.HEADLINE_END}\nb\n")
    cli.set_headline(readme, "new")
    assert readme.read_text() == f"a\n{cli.HEADLINE_BEGIN}\nnew\n{cli.HEADLINE_END}\nb\n"


@pytest.mark.parametrize("error, message", [
    ('OSError(28, "No space left on device", "/r/seg0003.bin")',
     "OSError: /r/seg0003.bin: No space left on device (the disk holding / is full ("),
    ("KeyboardInterrupt()", "KeyboardInterrupt: interrupted (Ctrl-C): a rerun resumes"),
])
def test_a_job_ends_in_one_line_on_a_full_disk_or_ctrl_c(tmp_path, error, message):
    script = tmp_path / "job.py"
    script.write_text("import sys\nfrom granflow.core import joblog\n"
                      f"joblog.start({str(tmp_path / 'job.log')!r})\n"
                      f"raise {error}\n")
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=60)
    log = (tmp_path / "job.log").read_text()
    assert res.returncode != 0 and "Traceback" not in log + res.stderr
    assert log.strip() == message or log.strip().startswith(message), log
    assert res.stderr.strip().startswith(message)
    if "No space" in message:  # the disk's free space and total, in words
        assert re.search(r"\(the disk holding / is full \([0-9.]+ [kMGT]?B(ytes)? free of "
                         r"[0-9.]+ [kMGT]?B(ytes)?\): free space there and run again\)$",
                         log.strip()), log


def test_a_job_keeps_the_traceback_of_a_bug(tmp_path):
    script = tmp_path / "job.py"
    script.write_text("from granflow.core import joblog\n"
                      f"joblog.start({str(tmp_path / 'job.log')!r})\n{{}}['nope']\n")
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=60)
    assert res.returncode != 0 and "Traceback" in (tmp_path / "job.log").read_text()
