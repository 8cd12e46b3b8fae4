"""Physics check of the foundation: arrest below the critical angle.

On a 10d x 10d base with h ~ 15d and Gamma = 0, theta = 20 deg must arrest (mean v_x below
1 % of sqrt(g d) within 5 s of simulated time after tilting) and theta = 28 deg must flow.
Runs both scenes side by side (one core each) and prints the mean v_x time series.

    .venv/bin/python benchmarks/physics_check.py [--dt 5e-5] [--out /tmp/granflow-physics]
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from granflow.model.material import Material
from granflow.model.scene import Bed, Box, G, Scene, Timing, Vibration, n_for_height
from granflow.run.rundir import RunState, run_time_series
from granflow.run.simulate import FixedController, simulate


def run(theta: float, dt: float, out: Path) -> tuple[float, list[tuple[float, float]], float]:
    box = Box(10, 10)
    scene = Scene(material=Material(), box=box, bed=Bed(), theta_deg=theta,
                  n_particles=n_for_height(15, box), vibration=Vibration(gamma=0.0),
                  timing=Timing(dt=dt, settle_time=0.5, tilt_time=0.2, segment_time=0.49,
                                max_time=5.0, average_time=0.49))
    run_dir = out / f"theta{theta:g}"
    t0 = time.monotonic()
    simulate(scene, run_dir, controller=FixedController(transient_time=4.9 - 0.49),
             scene_name=f"physics theta={theta:g}", log=lambda s: None)
    wall = time.monotonic() - t0
    ts = run_time_series(scene, run_dir, RunState.load(run_dir / "state.json"))
    state = RunState.load(run_dir / "state.json")
    t_rel = ts["time"].values - state.t_settled
    series = [(float(t), float(v)) for t, v in zip(t_rel, ts["mean_vx"].values)]
    return theta, series, wall


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=5e-5)
    ap.add_argument("--out", type=Path, default=Path("/tmp/granflow-physics"))
    args = ap.parse_args()
    v_ref = math.sqrt(G * 0.006)
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(run, [20.0, 28.0], [args.dt] * 2, [args.out] * 2))
    for theta, series, wall in results:
        print(f"theta = {theta:g} deg, N = {n_for_height(15, Box(10, 10))}, dt = {args.dt:g} s, "
              f"wall {wall:.0f} s")
        for t, v in series[:: max(1, len(series) // 12)] + [series[-1]]:
            print(f"  t = {t:5.2f} s  mean vx = {v:8.4f} m/s = {v / v_ref:8.4f} sqrt(gd)")
        below = [t for t, v in series if abs(v) < 0.01 * v_ref]
        last = series[-1][1] / v_ref
        verdict = (f"arrested (first below 1% sqrt(gd) at t = {below[0]:.2f} s)" if below
                   and abs(last) < 0.01 else "flowing")
        print(f"  -> {verdict}; final mean vx = {last:.4f} sqrt(gd)")


if __name__ == "__main__":
    main()
