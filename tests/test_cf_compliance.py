"""CF-1.10 compliance of every dataset kind, by the IOOS compliance checker (PyPI package
``compliance-checker``, in the ``test`` extra that setup.sh installs). On CI (``CI=true``, as
.ci/run runs) a missing checker fails the test; elsewhere it is skipped.

The datasets are small ones written by the writers' own functions: profiles.nc from
:func:`granflow.reduce.profiles.depth_profiles` (with its time series) on a lattice dump,
and sweep.nc, hstop.nc, fits.nc, phase.nc, ladder.nc as test_manual's ``writer_datasets``
makes them. Each must have 0 errors (the checker's high-priority failures) and raise no
exception inside the checker (sweep.nc's text ``scene`` coordinate among them).

Remaining warnings (medium priority, accepted and stated here, :data:`WARNINGS`, and in
docs/explanation/how-it-works.md):

* profiles.nc, CF 2.4: ``vx_slab(time, slab)`` has its further dimension ``slab`` right of
  T (recommended left of T, Z, Y, X); it keeps the layout the steady-state test reads.
* none on sweep.nc, hstop.nc, fits.nc, phase.nc and ladder.nc (compliance-checker 6.1).
  Low-priority suggestions are not counted.
"""

from __future__ import annotations

import importlib
import json
import os
from pathlib import Path

import numpy as np
import pytest
from helpers import synthetic_hstop
from test_manual import writer_datasets
from test_profiles import RHO, atoms, lattice, write

from granflow.analysis import fit_store
from granflow.analysis import sweep_fits as analysis
from granflow.core import provenance
from granflow.present import manual
from granflow.reduce import collect
from granflow.reduce.profiles import depth_profiles

#: the accepted warnings of each file: (section, the variable the message names)
WARNINGS: dict[str, set[tuple[str, str]]] = {"profiles.nc": {("§2.4 Dimensions", "vx_slab")}}


def _runner():
    """The checker's runner module; on CI a missing checker is a failure, not a skip."""
    try:
        return importlib.import_module("compliance_checker.runner")
    except ImportError as err:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"compliance-checker is not installed on CI ({err}): setup.sh "
                        "installs the 'test' extra, which lists it", pytrace=False)
        pytest.skip("compliance-checker not installed (bash setup.sh installs it)",
                    allow_module_level=True)


runner = _runner()
# the checker's own deprecation of its ioos_sos checks, which this test does not use
pytestmark = pytest.mark.filterwarnings("ignore:The ioos_sos checker is deprecated")


def check(path: Path, out: Path) -> tuple[list[str], list[str], bool]:
    """(errors, warnings, checker raised) of the cf:1.10 check of ``path``."""
    runner.CheckSuite.load_all_available_checkers()
    _, raised = runner.ComplianceChecker.run_checker(
        str(path), ["cf:1.10"], 0, "normal", output_filename=str(out), output_format="json")
    report = json.loads(out.read_text())["cf:1.10"]

    def failing(level: str) -> list[str]:
        return [f"{r['name']}: {m}" for r in report[level]
                if r["value"][0] < r["value"][1] for m in r["msgs"] or [""]]

    return failing("high_priorities"), failing("medium_priorities"), bool(raised)


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("cf")
    writer_datasets(tmp)
    out = {name: tmp / "results" / rel for name, rel in manual.DATASETS.items()}
    # fits.nc as the workflow's fit_laws makes it: from sweep.nc read back (its variables
    # keep that file's encoding, "coordinates" among them)
    sweep = collect.open_sweep(out["sweep.nc"])
    fit_store.write_fits(analysis.analysis_dataset(sweep, synthetic_hstop(),
                                                   include_unsteady=False),
                         tmp / "fits.csv", out["fits.nc"])
    x, y, z, box = lattice(4, 4, 6)
    dump = write(tmp / "a.dump", [(k * 1000, atoms(x, y, z, vx=0.01 * k), box)
                                  for k in range(3)])
    ds = depth_profiles(dump, z0=0.0, bin_width=0.003, density=RHO, dt=1e-5, d=0.006)
    assert "time" in ds.dims and np.all(np.diff(ds["time"].values) > 0)
    out["profiles.nc"] = tmp / "profiles.nc"
    provenance.write_dataset(ds, out["profiles.nc"])
    return out


@pytest.mark.parametrize("name", ["profiles.nc", *manual.DATASETS])
def test_cf_1_10_no_errors(files, name, tmp_path):
    errors, warnings, raised = check(files[name], tmp_path / "report.json")
    assert not raised, f"{name}: the checker raised inside a check"
    assert errors == [], f"{name}: {errors}"
    seen = {(w.split(": ")[0], w.split(": ")[1].split("'")[0]) for w in warnings}
    assert seen == WARNINGS.get(name, set()), \
        f"{name}: warnings changed, state them in the docstring: {warnings}"
