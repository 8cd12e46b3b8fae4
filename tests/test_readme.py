"""The README is a guide: short, every path and command it names exists (dry runs
where they are long), its headline is the generated one."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from granflow import cli

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def code_spans(text: str) -> list[str]:
    blocks = re.findall(r"```\w*\n(.*?)```", text, re.S)
    inline = re.findall(r"`([^`\n]+)`", re.sub(r"```.*?```", "", text, flags=re.S))
    lines = [line.strip() for b in blocks for line in b.splitlines()]
    indented = [line.strip() for line in text.splitlines() if line.startswith("    ")]
    return inline + lines + indented


def test_readme_is_short():
    assert len(README.splitlines()) <= 150


def test_every_linked_file_exists():
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README)
    assert len(links) > 10
    missing = [link for link in links if not (ROOT / link).exists()]
    assert not missing, missing


def test_every_repository_path_named_exists():
    paths = set()
    for span in code_spans(README):
        for word in span.split():
            word = word.strip("`,;()")
            if re.match(r"^(config|docs|profiles|src|tests|benchmarks|workflow)/", word) \
                    or word in ("setup.sh", "Snakefile", "README.md"):
                paths.add(word)
    assert "config/config.yaml" in paths and "profiles/slurm" in paths
    missing = [p for p in sorted(paths) if not (ROOT / p).exists()]
    assert not missing, missing


def test_every_granflow_subcommand_named_exists():
    names = {n for span in code_spans(README) for n in re.findall(r"granflow (\w+)", span)}
    assert {"estimate", "fig02", "vtk", "plot", "scene", "headline"} <= names
    sub = next(a for a in cli.parser()._actions if a.__class__.__name__ == "_SubParsersAction")
    assert names <= set(sub.choices), names - set(sub.choices)


def test_headline_is_the_generated_one():
    body = README.split(cli.HEADLINE_BEGIN)[1].split(cli.HEADLINE_END)[0].strip()
    assert body == (ROOT / "reference" / "headline" / "headline.md").read_text().strip()


def test_headline_table_is_what_granflow_headline_prints_for_its_stored_fits():
    """The README's table is `granflow headline`'s for the fits it was made from, kept in
    reference/headline/fits.csv: a hand edit of a number, or a table of other fits, fails."""
    from granflow.analysis import headline

    body = README.split(cli.HEADLINE_BEGIN)[1].split(cli.HEADLINE_END)[0]
    table = body[body.index("| law |"):].strip()
    stored = ROOT / "reference" / "headline" / "fits.csv"
    assert table == headline.markdown_of_csv(stored).strip()
    assert re.match(r"Made by commit `[0-9a-f]{7}` with `fidelity: quick` "
                    r"\(`snakemake --cores 2`", body.strip()), body.strip().splitlines()[0]


def test_set_headline_replaces_between_markers(tmp_path):
    p = tmp_path / "R.md"
    p.write_text(f"a\n{cli.HEADLINE_BEGIN}\nold\n{cli.HEADLINE_END}\nb\n")
    cli.set_headline(p, "new table\n")
    assert p.read_text() == f"a\n{cli.HEADLINE_BEGIN}\nnew table\n{cli.HEADLINE_END}\nb\n"
    p.write_text("no markers")
    with pytest.raises(ValueError, match="markers"):
        cli.set_headline(p, "x")


def test_readme_commands_dry_run_and_results_paths(tmp_path):
    """The two commands and the report target plan in a dry run (a copy of config/, not the
    project's results); every results/ and logs/ path the README names is planned."""
    shutil.copytree(ROOT / "config", tmp_path / "config")
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d",
           str(tmp_path), "-n", "--cores", "2"]
    # the README names the outputs of `all` and of the targets outside it (phase, ladder)
    out = subprocess.run(cmd + ["all", "report", "phase", "ladder"], capture_output=True,
                         text=True, timeout=600)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-2000:]
    smoke = subprocess.run(cmd + ["--config", "fidelity=smoke", "--quiet", "rules"],
                           capture_output=True, text=True, timeout=600)
    assert smoke.returncode == 0, smoke.stderr[-2000:]
    named = set()
    for span in code_spans(README):
        for word in span.split():
            if re.match(r"^(results|logs)/", word.strip("`,;()")):
                named.add(word.strip("`,;()"))
    assert len(named) >= 8
    for path in sorted(named):
        if path.startswith(("results/scenes/SCENE", "results/figures/fig02")) or \
                ".../" in path or "study~NAME" in path:
            continue  # written by the granflow commands or by a study of its own
        run = r"theta~[^/]+/N~[^/]+/gamma~[^/]+/dl~[0-9.]+(/p~[0-9a-f]{8})?/seed~[0-9]+"
        pattern = re.escape(path).replace(re.escape("<scene>"), run)
        pattern = pattern.replace(re.escape("theta~24/N~625/gamma~0/dl~0.333/seed~1"), run)
        if path.endswith("/"):
            pattern = pattern + ".*"
        assert re.search(pattern, text) or re.search(pattern.replace(r"\.png", r"\.pdf"),
                                                     text), path
