"""Every command checks all its outputs are writable before it writes any (issue 37, class 3).

The headline, scene, reduce, fig02 and vtk commands are held to it in
tests/test_refusals_files.py; here the commands that write the stored data of a results page:
``granflow vibration store`` (three files) and ``granflow vibration figure``.
"""

from __future__ import annotations

from granflow import cli
from granflow.present import vibration_page


def _run(args, capsys):
    code = cli.main(args)
    return code, capsys.readouterr().err.strip()


def test_vibration_store_checks_its_three_files_first(tmp_path, capsys):
    data = tmp_path / "vibration"
    data.mkdir()
    old = data / vibration_page.FITS_CSV
    old.write_text("old\n")
    last = data / vibration_page.PROVENANCE
    last.write_text("{}\n")
    last.chmod(0o444)
    code, err = _run(["vibration", "store", str(data), "--moving", str(tmp_path / "m"),
                      "--still", str(tmp_path / "s")], capsys)
    assert code == 2 and err == (f"granflow vibration: {last} is read-only: make it writable "
                                 "or write elsewhere")
    assert old.read_text() == "old\n" and not (data / vibration_page.PROFILES_NC).exists()


def test_vibration_store_refuses_a_data_path_that_is_a_file(tmp_path, capsys):
    data = tmp_path / "vibration"
    data.write_text("a file\n")
    code, err = _run(["vibration", "store", str(data)], capsys)
    assert code == 2 and f"DATA {data} is a regular file, not a directory" in err
    assert data.read_text() == "a file\n"


def test_vibration_figure_checks_its_png_before_drawing(tmp_path, capsys):
    out = tmp_path / "docs"
    out.mkdir()
    png = out / f"{cli.VIBRATION_FIGURE}.png"
    png.write_bytes(b"old")
    png.chmod(0o444)
    code, err = _run(["vibration", "figure", str(tmp_path / "no-data"), "--out", str(out)],
                     capsys)
    assert code == 2 and f"--out {png} is read-only" in err  # before the data is read
    assert png.read_bytes() == b"old"
    assert sorted(p.name for p in out.iterdir()) == [png.name]
