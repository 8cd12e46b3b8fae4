"""The results pages' tables are what their commands print from the stored data
(granflow.present.pages, `granflow tables NAME`): each block of a page equals the command's
output, and every table of a results page stands inside a block a command prints."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from granflow import cli
from granflow.present import pages

ROOT = Path(__file__).resolve().parents[1]
EXPLANATION = ROOT / "docs" / "explanation"

#: every generated block of the results pages: page -> marker name -> the command printing it
#: (hstop.md's and vibration.md's own tests hold theirs to their commands)
GENERATED = {
    "hstop.md": {"hstop-tables": "granflow hstop-tables --hstop reference/hstop/eq1x3-hstop.nc"},
    "vibration.md": {"vibration": "granflow vibration page reference/vibration"},
    **{Path(page).name: {} for page, _ in pages.BLOCKS.values()},
}
for _name, (_page, _) in pages.BLOCKS.items():
    GENERATED[Path(_page).name][_name] = f"granflow tables {_name}"

#: pages whose tables are not results: what a path holds, which test checks what
NOT_RESULTS = {"how-it-works.md", "observables.md", "mesh-bed.md"}
#: results pages whose tables are not printed by a command yet
NOT_YET = {"speed.md": "its measurements have no stored data and no generated block yet"}


@pytest.mark.parametrize("name", sorted(pages.BLOCKS))
def test_the_page_carries_what_granflow_tables_prints(name, capsys):
    page_path, _ = pages.BLOCKS[name]
    assert cli.main(["tables", name, "--root", str(ROOT)]) == 0
    printed = capsys.readouterr().out
    block = pages.page_block((ROOT / page_path).read_text(), name)
    assert block.strip() == printed.strip(), f"run `granflow tables {name} --page`"


def test_page_option_writes_between_the_markers(tmp_path):
    text = "a\n<!-- x:begin -->\nold\n<!-- x:end -->\nb\n"
    assert pages.replace_block(text, "x", "new\n") == \
        "a\n<!-- x:begin -->\nnew\n<!-- x:end -->\nb\n"
    with pytest.raises(ValueError, match="markers"):
        pages.page_block("no markers", "x")
    with pytest.raises(ValueError, match="no such block"):
        pages.block("nothing", ROOT)


def _tables_outside_blocks(text: str, names) -> list[str]:
    """The header lines of the tables outside the blocks ``names``; a table of config keys
    (header ``| key | ...``) is no result and is left out (its keys are checked below)."""
    for name in names:
        begin, end = pages.begin_marker(name), pages.end_marker(name)
        text = re.sub(re.escape(begin) + ".*?" + re.escape(end), "", text, flags=re.S)
    lines = text.splitlines()
    return [lines[i - 1] for i, ln in enumerate(lines) if ln.startswith("|---") and i
            and not lines[i - 1].startswith("| key |")]


def test_the_config_tables_of_the_results_pages_name_schema_keys():
    from granflow.present import manual
    keys = {path for path, _ in manual.config_keys()}
    for path in EXPLANATION.glob("*.md"):
        rows = re.findall(r"^\| key \|.*?\n\n", path.read_text() + "\n\n", re.S | re.M)
        for table in rows:
            for cell in re.findall(r"^\| ((?:`[^`]+`(?:, )?)+) \|", table, re.M):
                for key in re.findall(r"`([^`]+)`", cell):
                    assert key in keys, f"{path.name}: {key} is no config key"


@pytest.mark.parametrize("path", sorted(EXPLANATION.glob("*.md")), ids=lambda p: p.name)
def test_every_table_of_a_results_page_is_printed_by_a_command(path):
    if path.name in NOT_RESULTS:
        pytest.skip("not a results page")
    if path.name in NOT_YET:
        pytest.xfail(NOT_YET[path.name])
    text = path.read_text()
    names = GENERATED.get(path.name, {})
    for name, command in names.items():
        assert pages.begin_marker(name) in text, f"{path.name}: no block {name} ({command})"
        assert f"`{command.split(' reference/')[0]}" in text or command in text, \
            f"{path.name}: the page does not name the command {command!r}"
    loose = _tables_outside_blocks(text, names)
    assert not loose, f"{path.name}: {len(loose)} table(s) outside a generated block"
