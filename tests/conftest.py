"""Shared fixtures: the repository root, the default config and a tiny scene."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from granflow.model import config as gconfig
from granflow.model.material import Material
from granflow.model.scene import Bed, Box, Scene, Timing, Vibration

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def root() -> Path:
    return ROOT


@pytest.fixture
def user() -> dict:
    """config/config.yaml as the user wrote it (before presets and defaults)."""
    return yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


def resolve_config(cfg: dict) -> dict:
    """A user config resolved against the shipped presets (validated, defaults filled in)."""
    return gconfig.resolve(cfg, ROOT / "config" / "presets")


def tiny_scene(**overrides) -> Scene:
    """A scene of a few hundred beads that LIGGGHTS runs in seconds."""
    kwargs = dict(material=Material(), box=Box(8, 8), bed=Bed(), theta_deg=24.0,
                  n_particles=300, vibration=Vibration(gamma=0.0),
                  timing=Timing(dt=1e-4, settle_time=0.2, tilt_time=0.1, segment_time=0.098,
                                max_time=0.4, average_time=0.196))
    kwargs.update(overrides)
    return Scene(**kwargs)
