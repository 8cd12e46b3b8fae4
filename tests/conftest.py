"""Shared fixtures: the repository root, the default config, and a skip where LIGGGHTS is
missing."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from helpers import ROOT

from granflow.engine import liggghts_run


@pytest.fixture
def root() -> Path:
    return ROOT


@pytest.fixture
def user() -> dict:
    """config/config.yaml as the user wrote it (before presets and defaults)."""
    return yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


@pytest.fixture(scope="session")
def liggghts_available() -> None:
    """Skip the test, naming why, where no LIGGGHTS binary can be found."""
    try:
        liggghts_run.executable()
    except liggghts_run.LiggghtsError as err:
        pytest.skip(str(err))
