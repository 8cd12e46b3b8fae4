"""Physics validation of the reducers on real tiny LIGGGHTS runs.

* A pile at rest: sigma_zz(z) is the weight of the beads above, rho g cos(theta) int phi dz.
* A steady flow: sigma_xz / sigma_zz = tan(theta) in the bulk (paper Fig. 4b).
"""

import math

import numpy as np
import pytest

from granflow.model.material import Material
from granflow.model.scene import Bed, Box, G, Scene, Timing, Vibration
from granflow.run.reduction import reduce_run
from granflow.run.simulate import FixedController, simulate

pytestmark = pytest.mark.liggghts


def _run(tmp_path, theta, n, flow_time):
    scene = Scene(material=Material(), box=Box(8, 8), bed=Bed(), theta_deg=theta,
                  n_particles=n, vibration=Vibration(gamma=0.0),
                  timing=Timing(dt=1e-4, settle_time=0.3, tilt_time=0.1, segment_time=0.49,
                                max_time=flow_time, average_time=0.98))
    run = tmp_path / "run"
    simulate(scene, run, controller=FixedController(flow_time - 0.98), log=lambda s: None)
    ds = reduce_run(run / "manifest.json", tmp_path / "profiles.nc", bin_width_over_d=0.5)
    return scene, ds


def _overburden(ds, density):
    """rho g int_z^inf phi dz' at each bin centre (half of the bin's own content)."""
    phi = ds["phi"].values
    dz = float(ds["z"][1] - ds["z"][0])
    above = np.cumsum(phi[::-1])[::-1] - phi / 2
    return density * G * dz * above


def _bulk(ds, scene):
    h = float(ds["free_surface"][-20:].mean())
    z = ds["z"].values
    return (z > 0.5 * scene.d) & (z < h - 2 * scene.d)


def test_pile_at_rest_carries_its_weight(tmp_path):
    scene, ds = _run(tmp_path, theta=0.0, n=500, flow_time=1.96)
    assert float(abs(ds["mean_vx"][-10:]).max()) < 1e-3
    bulk = _bulk(ds, scene)
    assert bulk.sum() >= 4
    weight = _overburden(ds, scene.material.density)
    ratio = ds["sigma_zz"].values[bulk] / weight[bulk]
    np.testing.assert_allclose(ratio, 1.0, atol=0.05)


def test_steady_flow_shear_over_normal_stress_is_tan_theta(tmp_path):
    scene, ds = _run(tmp_path, theta=28.0, n=500, flow_time=3.92)
    vx = ds["mean_vx"].values
    assert vx[-1] > 0.1  # it flows
    bulk = _bulk(ds, scene)
    ratio = (ds["sigma_xz"] / ds["sigma_zz"]).values[bulk]
    assert abs(ratio.mean() / math.tan(math.radians(28.0)) - 1) < 0.05, ratio
