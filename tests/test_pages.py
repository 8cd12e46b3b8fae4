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
    "hstop.md": {"hstop-tables": "granflow hstop-tables --hstop reference/headline/hstop.nc"},
    "vibration.md": {"vibration": "granflow vibration page reference/vibration"},
    **{Path(page).name: {} for page, _ in pages.BLOCKS.values()},
}
for _name, (_page, _) in pages.BLOCKS.items():
    GENERATED[Path(_page).name][_name] = f"granflow tables {_name}"

#: pages whose tables are not results: what a path holds, which test checks what
NOT_RESULTS = {"how-it-works.md", "observables.md", "mesh-bed.md"}
#: results pages whose tables are not printed by a command yet
NOT_YET: dict[str, str] = {}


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


def test_table2_page_is_the_default_grid():
    """Every row of docs/reference/table2.md is a `grid` row of config/config.yaml (d/λ, θ,
    every N, every Γ, and runs = N × Γ), and every grid row of Table 2 is on the page (the
    Γ = 0 control v20ctl is the config's, not the paper's)."""
    import yaml
    page = (ROOT / "docs" / "reference" / "table2.md").read_text()
    rows = re.findall(r"^\| 1/(\d+) \| ([\d.]+) \| ([\d, ]+) \| ([\d., ]+) \| (\d+) \|$",
                      page, re.M)
    on_page = set()
    for dl, theta, ns, gammas, runs in rows:
        n = tuple(int(x) for x in ns.split(", "))
        g = tuple(float(x) for x in gammas.split(", "))
        assert int(runs) == len(n) * len(g), (theta, ns, gammas, runs)
        on_page.add((float(dl), float(theta), n, g))
    grid = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["grid"]
    in_config = {(float(r["lambda_over_d"]), float(r["theta"]), tuple(r["N"]),
                  tuple(float(x) for x in r["gamma"])) for r in grid if r["id"] != "v20ctl"}
    assert on_page == in_config, (on_page ^ in_config)


def test_the_path_tables_of_the_manual_name_what_exists():
    """A table of paths (header ``| path | what |``) under docs/ names paths that exist, and
    the files it lists in a directory's row (``common.smk`` beside ``workflow/rules/``) too;
    what the workflow writes (results/, logs/) is checked by the README's dry-run test."""
    checked = 0
    for page in (ROOT / "docs").rglob("*.md"):
        for table in re.findall(r"^\| path \| what \|\n\|---\|---\|\n((?:\|.*\n)+)",
                                page.read_text(), re.M):
            for first, rest in re.findall(r"^\| `([^`]+)` \| (.*) \|$", table, re.M):
                if first.startswith(("results/", "logs/")):
                    continue
                assert (ROOT / first).exists(), f"{page.name}: {first}"
                checked += 1
                if first.endswith("/"):
                    for name in re.findall(r"`([\w.-]+\.(?:smk|yaml|md|py)|[\w-]+/)`", rest):
                        assert (ROOT / first / name).exists(), f"{page.name}: {first}{name}"
    assert checked >= 8


def test_the_tests_a_page_quotes_exist():
    """A table row quoting a test (`` `test_x.py::test_y` ``) names a test that exists, so
    the numbers beside it are what that test checks."""
    named = set()
    for page in (ROOT / "docs").rglob("*.md"):
        named |= set(re.findall(r"`(test_\w+\.py)::(test_\w+)", page.read_text()))
    assert named
    for module, test in sorted(named):
        source = (ROOT / "tests" / module).read_text()
        assert re.search(rf"^def {test}\(", source, re.M), f"{module}::{test}"


def test_tables_page_rewrites_only_its_block(tmp_path, capsys):
    """`granflow tables NAME --page --root DIR` rewrites the block of DIR's page and nothing
    else of it."""
    import shutil
    for name in ("config", "reference"):
        shutil.copytree(ROOT / name, tmp_path / name)
    page = tmp_path / "docs" / "explanation" / "measurements.md"
    page.parent.mkdir(parents=True)
    text = (ROOT / "docs" / "explanation" / "measurements.md").read_text()
    page.write_text(pages.replace_block(text, "cost-presets", "stale\n"))
    assert cli.main(["tables", "cost-presets", "--page", "--root", str(tmp_path)]) == 0
    assert page.read_text() == text


def test_the_default_run_table_reads_its_stored_numbers(tmp_path):
    """The default run's block: the measured wall beside the banner's values (their error
    in per cent of the measured), each part's share of the core-seconds."""
    import json

    from granflow.present import pages

    data = {"seeds": [1, 2, 3], "scene_runs": 66, "chains": 57, "wall_s": 3600.0,
            "exit_status": 0,
            "core_s": {"simulate": 3000.0, "reduce_profiles": 100.0, "hstop_step": 3500.0,
                       "other": 400.0},
            "bead_seconds": {"scenes": 4.0e5, "chains": 1.1e6}, "chain_liggghts_cpu_s": 1400.0,
            "peak_rss_mb": 1024.0, "peak_disk_mb": 2048.0, "disk_left_mb": 512.0,
            "predicted_wall_s": {"lower": 1800.0, "upper": 7200.0, "expected": 4500.0,
                                 "expected, calibrated on seed 1": 3240.0}}
    (tmp_path / pages.DEFAULT_RUN).parent.mkdir(parents=True)
    (tmp_path / pages.DEFAULT_RUN).write_text(json.dumps(data))
    text = pages.default_run_table(tmp_path)
    assert "| wall time on 2 cores | 60 min | lower 30 min, expected 75 min (+25%), " \
           "upper 120 min |" in text
    assert "calibrated on seed 1 | | 54 min (-10%) |" in text
    assert "| h_stop chains: hstop_step | 3,500 | 50% | 1,100,000 |" in text
    assert "| total | 7,000 | | 1,500,000 |" in text
    assert "1.00 GB" in text and "2.00 GB, 0.50 GB" in text


def test_page_option_checks_the_page_writable_before_it_writes(tmp_path, capsys):
    # a copy of the project's stored data and page, the page read-only: refused, naming it
    (tmp_path / "reference" / "speed").mkdir(parents=True)
    (tmp_path / "docs" / "explanation").mkdir(parents=True)
    for rel in ("reference/speed/default-run.json", "docs/explanation/speed.md"):
        (tmp_path / rel).write_bytes((ROOT / rel).read_bytes())
    page = tmp_path / "docs" / "explanation" / "speed.md"
    stale = pages.replace_block(page.read_text(), "default-run", "stale\n")
    page.write_text(stale)
    page.chmod(0o444)
    try:
        assert cli.main(["tables", "default-run", "--page", "--root", str(tmp_path)]) != 0
        assert str(page) in capsys.readouterr().err and page.read_text() == stale
        assert not list(page.parent.glob("*.part"))
    finally:
        page.chmod(0o644)
    assert cli.main(["tables", "default-run", "--page", "--root", str(tmp_path)]) == 0
    assert pages.page_block(page.read_text(), "default-run").strip() == \
        pages.block("default-run", tmp_path).strip()
