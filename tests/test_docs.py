"""The manual (docs/ and README.md) holds pages, not data; stored data lives in reference/."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA_SUFFIXES = (".nc", ".gz", ".json", ".csv")


def test_docs_hold_no_data_files():
    data = [p for p in (ROOT / "docs").rglob("*") if p.is_file()
            and p.name.endswith(DATA_SUFFIXES)]
    assert not data, data


def test_every_stored_file_is_described_in_reference_readme():
    readme = (ROOT / "reference" / "README.md").read_text()
    for path in (ROOT / "reference").rglob("*"):
        if path.is_file() and path.name != "README.md":
            top = path.relative_to(ROOT / "reference").parts
            assert f"`{top[0]}/" in readme, path
            if top[0] != "ladder-chains":  # seven chains, described as one set
                assert f"`{path.name}`" in readme, path
