"""The manual (docs/ and README.md) holds pages, not data; stored data lives in reference/."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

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


#: what makes a page a run log instead of a manual: a heading that dates a run or names the
#: commit it ran on, an absolute path of a machine, an account of the work's own rounds
HISTORY = {
    "heading with a date or commit": re.compile(
        r"^#{1,6} .*(\b\d{4}-\d{2}-\d{2}\b|\b20\d{2}\b|\bcommit\b|\bsessions?\b)", re.M | re.I),
    "absolute machine path": re.compile(
        r"(?<![\w.~:/-])/(work|tmp|home|root|mnt|scratch|srv|Users)/"),
    "history of the work": re.compile(
        r"\b(sessions?|that day|of that day|yesterday|of today|this VM|this machine)\b", re.I),
}


#: what dates a page or tells the work's story in its prose; a generated block (between
#: ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->``) may date the stored data it prints
STORY = {
    "a date in the prose": re.compile(r"\b20\d{2}-\d{2}-\d{2}\b"),
    "the work's own story": re.compile(
        r"\b(the issue|this issue|the issue's|an issue asks|this work|before this work|"
        r"today|the round|this round|(first|second|third|last) round)\b", re.I),
}
#: pages another change rewrites: their prose still dates its measurements
STORY_PENDING: dict[str, str] = {}


def _pages() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def _prose(text: str) -> str:
    """``text`` without its generated blocks and the README's headline block."""
    return re.sub(r"<!-- ([\w-]+):begin -->.*?<!-- \1:end -->", "", text, flags=re.S)


@pytest.mark.parametrize("path", _pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_pages_tell_no_story_of_the_work(path: Path):
    if path.name in STORY_PENDING:
        pytest.xfail(STORY_PENDING[path.name])
    text = _prose(path.read_text())
    found = [f"{what}: {m.group(0).strip()!r} (line {text[:m.start()].count(chr(10)) + 1})"
             for what, pattern in STORY.items() for m in pattern.finditer(text)]
    assert not found, found


@pytest.mark.parametrize("path", _pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_pages_carry_no_history(path: Path):
    text = path.read_text()
    found = [f"{what}: {m.group(0).strip()!r} (line {text[:m.start()].count(chr(10)) + 1})"
             for what, pattern in HISTORY.items() for m in pattern.finditer(text)]
    assert not found, found


def test_docs_are_organised_by_the_four_kinds():
    kinds = ("tutorial", "how-to", "reference", "explanation")
    loose = [p.name for p in (ROOT / "docs").glob("*.md")]
    assert not loose, f"pages outside {kinds}: {loose}"
    readme = (ROOT / "README.md").read_text()
    for kind in kinds:
        assert any((ROOT / "docs" / kind).glob("*.md")), kind
        assert f"](docs/{kind}/" in readme, f"the README links no {kind} page"


def test_every_relative_link_of_the_manual_resolves():
    pages = [ROOT / "README.md", ROOT / "config" / "README.md", ROOT / "reference" / "README.md",
             *(ROOT / "docs").rglob("*.md")]
    broken = [(str(p.relative_to(ROOT)), t) for p in pages
              for t in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", p.read_text())
              if not re.match(r"^[a-z]+:", t) and not (p.parent / t).exists()]
    assert not broken, broken


def test_every_page_of_the_manual_is_reached_from_the_readme():
    """Following the relative links from README.md reaches every page under docs/."""
    seen, todo = set(), [ROOT / "README.md"]
    while todo:
        page = todo.pop()
        if page in seen or not page.is_file() or page.suffix != ".md":
            continue
        seen.add(page)
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if not re.match(r"^[a-z]+:", target):
                todo.append((page.parent / target).resolve())
    orphans = [p.relative_to(ROOT).as_posix() for p in (ROOT / "docs").rglob("*.md")
               if p.resolve() not in seen]
    assert not orphans, orphans
