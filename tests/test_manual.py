"""The generated reference pages (granflow.present.manual, `granflow manual`): every config
key, every dataset variable, every module and rule file has its entry, and the pages under
docs/reference/ are what the generators print."""

from __future__ import annotations

import gzip
import json
import re
from pathlib import Path

import pytest
import xarray as xr
from helpers import synthetic_hstop, synthetic_sweep
from test_phase import _synthetic_phase

from granflow import cli
from granflow.analysis import fit_store
from granflow.analysis import sweep_fits as analysis
from granflow.core import provenance
from granflow.present import manual
from granflow.reduce import collect
from granflow.run.hstop import collect_hstop
from granflow.studies import ladder

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "docs" / "reference"
STORED = ROOT / "reference"


def test_config_page_is_the_generated_one():
    assert (REFERENCE / "config.md").read_text() == manual.config_reference()


def test_every_config_key_has_a_described_entry():
    page = (REFERENCE / "config.md").read_text()
    keys = list(manual.config_keys())
    assert len(keys) > 100
    for path, node in keys:
        assert f"| `{path}` |" in page, path
        assert str(node.get("description", "")).strip(), f"{path}: no description in the schema"


def test_cli_prints_the_pages(capsys):
    assert cli.main(["manual", "config"]) == 0
    assert capsys.readouterr().out == manual.config_reference()
    assert cli.main(["manual", "layout"]) == 0
    assert capsys.readouterr().out == (REFERENCE / "layout.md").read_text()


def writer_datasets(tmp: Path) -> dict[str, xr.Dataset]:
    """Small sweep.nc, hstop.nc, fits.nc, phase.nc and ladder.nc, each made and written by
    its writer's own functions (what the workflow's adapters call), then read back."""
    res = tmp / "results"
    paths = {name: res / rel for name, rel in manual.DATASETS.items()}
    for p in paths.values():
        p.parent.mkdir(parents=True, exist_ok=True)
    sweep = synthetic_sweep()
    collect.write_sweep(sweep, paths["sweep.nc"])
    chains = sorted((STORED / "ladder-chains").rglob("hstop.json"))
    provenance.write_dataset(collect_hstop([json.loads(p.read_text()) for p in chains],
                                           d=0.006), paths["hstop.nc"])
    fits = analysis.analysis_dataset(sweep, synthetic_hstop(), include_unsteady=False)
    fit_store.write_fits(fits, tmp / "fits.csv", paths["fits.nc"])
    provenance.write_dataset(_synthetic_phase(), paths["phase.nc"])
    stored = tmp / "stored-fits.nc"
    seed2 = STORED / "ladder-studies" / "quick-base20x20" / "seed~2"
    stored.write_bytes(gzip.decompress((seed2 / "fits.nc.gz").read_bytes()))
    with xr.open_dataset(stored) as ds:  # as workflow/scripts/ladder_table.py reads a study
        laws = ladder.merge_studies([ladder.read_fits(provenance.text_labels(ds.load()),
                                                      seed=2)])
    cost = json.loads((seed2 / "cost.json").read_text())
    name = "quick-base20x20"
    priced = {name: ladder.priced(ladder.rung(name), ROOT / "config" / "config.yaml")}
    rung = ladder.ladder_dataset({name: laws}, {name: {2: cost}},
                                 {r.name: r.knob for r in ladder.RUNGS}, priced)
    provenance.write_dataset(rung, paths["ladder.nc"])
    return manual.open_datasets(res)


@pytest.fixture(scope="module")
def datasets(tmp_path_factory) -> dict[str, xr.Dataset]:
    return writer_datasets(tmp_path_factory.mktemp("datasets"))


def test_every_dataset_variable_appears_with_its_dims_and_units(datasets):
    assert set(datasets) == set(manual.DATASETS)
    page = (REFERENCE / "datasets.md").read_text()
    generated = manual.dataset_reference(datasets)
    for name, ds in datasets.items():
        section = page.split(f"## `{name}`")[1].split("\n## ")[0]
        for var in ds.variables:
            line = next(ln for ln in generated.split(f"## `{name}`")[1].splitlines()
                        if ln.startswith(f"| `{var}` |"))
            assert line in section, f"{name}: {var} missing or changed: {line}"


def test_layout_page_names_every_module_and_rule_file():
    page = (REFERENCE / "layout.md").read_text()
    assert page == manual.layout_map(ROOT)
    package = ROOT / "src" / "granflow"
    for path in package.rglob("*.py"):
        assert f"`{path.relative_to(package).as_posix()}`" in page, path
    smk = [*ROOT.glob("*.smk"), *(ROOT / "workflow").rglob("*.smk")]
    assert smk and all(p.parent == ROOT / "workflow" / "rules" for p in smk), smk
    for path in smk:
        assert f"`{path.name}`" in page, path
    for path in (ROOT / "workflow" / "scripts").glob("*.py"):
        assert f"`{path.name}`" in page.split("## `workflow/scripts/`")[1], path
    layers = re.findall(r"^### (.+)$", page, re.M)
    assert len(layers) == len(set(layers)), f"a layer twice: {layers}"
    assert not re.search(r"^- `[^`]+\.py`$", page, re.M), "a module without a docstring"


def test_the_datasets_page_lists_no_variable_the_writers_do_not_write(datasets):
    """Each section of datasets.md lists exactly the variables its writer writes: none
    missing (above), none left from an earlier writer."""
    page = (REFERENCE / "datasets.md").read_text()
    for name, ds in datasets.items():
        section = page.split(f"## `{name}`")[1].split("\n## ")[0]
        listed = set(re.findall(r"^\| `([^`]+)` \|", section, re.M))
        assert listed == {str(v) for v in ds.variables}, \
            f"{name}: stale {sorted(listed - set(map(str, ds.variables)))}, " \
            f"missing {sorted(set(map(str, ds.variables)) - listed)}"


def test_every_dataset_the_manual_reads_has_a_section():
    """The datasets the README reads (granflow.open_dataset) are the reference's sections."""
    readme = (ROOT / "README.md").read_text()
    read = set(re.findall(r'open_dataset\("results/\w+/(\w+\.nc)"\)', readme))
    assert read == set(manual.DATASETS), read ^ set(manual.DATASETS)
    page = (REFERENCE / "datasets.md").read_text()
    for name in manual.DATASETS:
        assert f"## `{name}`" in page, name


def test_datasets_page_is_the_generated_one(datasets):
    """docs/reference/datasets.md is what `granflow manual datasets` prints from the writers'
    datasets, whole: titles, rows and order."""
    assert (REFERENCE / "datasets.md").read_text() == manual.dataset_reference(datasets)


def test_the_stored_datasets_of_real_runs_have_no_variable_the_page_lacks(tmp_path):
    """The datasets kept from real runs under reference/ (the ladder study's fits.nc and
    hstop.nc, the step-down study's hstop.nc) name no variable datasets.md does not list."""
    page = (REFERENCE / "datasets.md").read_text()
    seed2 = STORED / "ladder-studies" / "quick-base20x20" / "seed~2"
    fits = tmp_path / "fits.nc"
    fits.write_bytes(gzip.decompress((seed2 / "fits.nc.gz").read_bytes()))
    for name, path in (("fits.nc", fits), ("hstop.nc", seed2 / "hstop.nc"),
                       ("hstop.nc", STORED / "headline" / "hstop.nc")):
        section = page.split(f"## `{name}`")[1].split("\n## ")[0]
        listed = set(re.findall(r"^\| `([^`]+)` \|", section, re.M))
        with xr.open_dataset(path) as ds:
            missing = sorted(set(map(str, ds.variables)) - listed)
        assert not missing, f"{path.relative_to(ROOT)}: {missing} not in datasets.md"
