"""The typed Scene: vibration, time step and sampling, N and height, the time scales.
Its refusals are in test_refusals_scene.py."""

import pytest
from helpers import tiny_scene

from granflow.model import contact
from granflow.model.material import Material
from granflow.model.scene import (
    Box,
    Scene,
    Timing,
    Vibration,
    n_for_height,
    scale_paper_n,
)


def test_amplitude_from_gamma():
    vib = Vibration(gamma=2.13, frequency=1 / 0.0245)
    # A = Gamma g / (2 pi f)^2 = 2.13 x 9.81 m/s^2 x (0.0245 s / 2 pi)^2 (0.053 d for d = 6 mm)
    assert vib.amplitude == pytest.approx(3.17703e-4, rel=1e-5)


@pytest.mark.parametrize("dt", [5e-5, 7.3e-5, 1e-4, 1e-6])
def test_dt_divides_period_exactly(dt):
    s = tiny_scene(timing=Timing(dt=dt))
    n = s.vibration.period / s.dt
    assert n == pytest.approx(round(n), abs=1e-9)
    assert s.steps_per_period % s.timing.samples_per_period == 0
    assert s.dt <= dt * (1 + 1e-12)
    assert s.sample_every * s.timing.samples_per_period == s.steps_per_period


def test_paper_period_and_sampling():
    s = tiny_scene(timing=Timing(dt=1e-6))
    assert s.steps_per_period == 24500  # 24.5 ms at 1e-6 s
    assert s.sample_every == 6125  # T / 4


def test_n_for_height_matches_fig2_caption():
    assert n_for_height(25, Box(20, 100)) == 62500
    assert scale_paper_n(62500, Box(10, 10)) == 3125
    s = tiny_scene(box=Box(20, 100), n_particles=62500)
    assert s.nominal_height_over_d() == pytest.approx(25)


def test_time_scales():
    m = Material()
    assert contact.rayleigh_time(m) == pytest.approx(3.78e-4, rel=0.01)
    assert contact.hertz_collision_time(m, 1.0) == pytest.approx(0.77e-3, rel=0.03)


def test_round_trip_dict():
    s = tiny_scene(vibration=Vibration(gamma=4.26))
    assert Scene.from_dict(s.to_dict()) == s
