"""pyproject.toml builds without setuptools' deprecation warnings (issue 36, item 8): the
license is an SPDX expression (PEP 639), and the build needs a setuptools that reads one."""

from __future__ import annotations

import re
import tomllib

import pytest
from helpers import ROOT


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_license_is_an_spdx_expression():
    license_ = _pyproject()["project"]["license"]
    # a TOML table ({text = ...} or {file = ...}) is deprecated from 2027-02-18
    assert isinstance(license_, str), f"project.license = {license_!r}: not an SPDX string"
    licenses = pytest.importorskip("packaging.licenses")
    assert licenses.canonicalize_license_expression(license_) == license_
    # the SPDX expression replaces the License :: classifiers (setuptools refuses both)
    classifiers = _pyproject()["project"].get("classifiers", [])
    assert not [c for c in classifiers if c.startswith("License ::")]


def test_build_needs_a_setuptools_that_reads_spdx():
    """setuptools reads project.license as an SPDX string from version 77 on."""
    requires = _pyproject()["build-system"]["requires"]
    pins = [re.fullmatch(r"setuptools\s*>=\s*(\d+)(\.\d+)*", r.strip()) for r in requires]
    found = [int(m.group(1)) for m in pins if m]
    assert found and found[0] >= 77, requires
