"""Measured restitution and steps per contact against the time step (paper material).

For each dt, impact speed and contact (bead/bead, bead/wall) one LIGGGHTS collision is run
at each of several phases of the first touch within a step; the table gives the mean
restitution, its spread over the phases, the mean steps in contact and the contact time over
the damped-Hertz reference (contact.damped_hertz_collision). Feeds the speed/accuracy
study of the time step ("restitution at 1e-4 was not checked").

    .venv/bin/python benchmarks/restitution_vs_dt.py [--phases 4] [--speeds 0.1 1.0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from granflow.engine import collision
from granflow.model import contact
from granflow.model.material import Material

DTS = (1e-6, 2e-6, 5e-6, 1e-5, 2e-5, 5e-5, 1e-4, 2e-4)


def measure(material: Material, dt: float, speed: float, wall: bool, phases: int) -> dict:
    """Mean and spread of e, steps in contact and t_c over ``phases`` touch phases."""
    runs = []
    for k in range(phases):
        approach = 10.0 + (k + 0.5) / phases
        try:
            runs.append(collision.measure_restitution(material, dt, speed, wall=wall,
                                                      approach_steps=approach))
        except (collision.CollisionError, RuntimeError) as err:
            return {"error": str(err)}
    e = np.array([r.restitution for r in runs])
    ref = contact.damped_hertz_collision(material, speed, wall=wall)
    return {"e_mean": e.mean(), "e_spread": e.max() - e.min(),
            "steps": np.mean([r.steps_in_contact for r in runs]),
            "tc_ratio": np.mean([r.contact_time for r in runs]) / ref.contact_time}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--phases", type=int, default=4,
                        help="touch phases within a step per point (default 4)")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.1, 1.0])
    args = parser.parse_args()
    material = Material()
    t_r = contact.rayleigh_time(material)
    print(f"paper material, e_input = {material.restitution}, T_R = {t_r:.3g} s, "
          f"{args.phases} touch phases per point")
    print(f"{'contact':9} {'v (m/s)':>7} {'dt (s)':>8} {'dt/T_R':>7} {'e':>7} "
          f"{'e spread':>8} {'steps':>7} {'t_c/ref':>7}")
    start = time.perf_counter()
    for wall in (False, True):
        for speed in args.speeds:
            for dt in DTS:
                row = measure(material, dt, speed, wall, args.phases)
                name = "bead/wall" if wall else "bead/bead"
                head = f"{name:9} {speed:7.2g} {dt:8.0e} {dt / t_r:7.3f}"
                if "error" in row:
                    print(f"{head} failed: {row['error']}")
                    continue
                print(f"{head} {row['e_mean']:7.4f} {row['e_spread']:8.4f} "
                      f"{row['steps']:7.1f} {row['tc_ratio']:7.4f}")
    print(f"total wall time {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
