"""The one atomic writer (granflow.core.atomic): all of the new file, or the old one."""

import pytest

from granflow.core.atomic import atomic_write_text, replacing


def test_write_replaces_whole_and_leaves_no_part(tmp_path):
    path = tmp_path / "new" / "state.json"  # the directory is made
    atomic_write_text(path, "one")
    atomic_write_text(path, "two")
    assert path.read_text() == "two"
    assert sorted(p.name for p in path.parent.iterdir()) == ["state.json"]


def test_failed_write_keeps_the_old_file(tmp_path):
    path = tmp_path / "fits.csv"
    path.write_text("old")
    with pytest.raises(RuntimeError, match="disk full"):
        with replacing(path) as tmp:
            tmp.write_text("half of the ne")
            raise RuntimeError("disk full")
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fits.csv"]


def test_a_directory_is_refused(tmp_path):
    with pytest.raises(IsADirectoryError, match="it is a directory"):
        atomic_write_text(tmp_path, "x")


def test_own_temporary_name(tmp_path):
    path = tmp_path / "seg0001.bin"
    with replacing(path, tmp=tmp_path / "seg0001.part.bin") as tmp:
        assert tmp.name == "seg0001.part.bin"
        tmp.write_bytes(b"\x00\x01")
    assert path.read_bytes() == b"\x00\x01" and not tmp.exists()
