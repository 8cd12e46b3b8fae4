"""Shared fixtures: the repository root, the default config and a tiny scene."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from helpers import ROOT


@pytest.fixture
def root() -> Path:
    return ROOT


@pytest.fixture
def user() -> dict:
    """config/config.yaml as the user wrote it (before presets and defaults)."""
    return yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
