"""LIGGGHTS throughput of the default scene: flowing particle-steps per second, tuned or not.

The default scene is the quick preset's g24a top point: a 10d x 10d base, theta = 24 deg,
N = 1875 beads (h ~ 15d), dt ~ 5e-5 s, with the production dumps (atoms every T/4, contacts
every T). A flowing restart is made once with granflow.simulate (settle 0.5 s, tilt 0.2 s,
one 0.49 s segment of flow); every variant then runs the same few vibration periods from it.
Variants are run interleaved (round-robin, ``--repeats`` times) so that a drift of the
machine's load hits them all alike; the table gives the median LIGGGHTS loop time and the
ratio of each to granflow's configuration (the first row).

    .venv/bin/python benchmarks/throughput.py [--periods 3] [--repeats 3] [--workdir DIR]

Particle-steps count the flowing beads only (the bed's few spheres are not integrated).
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

from granflow import config as gconfig
from granflow import liggghts_input, liggghts_run
from granflow.simulate import FixedController, simulate
from granflow.sweep import ScenePoint, scene

ROOT = Path(__file__).resolve().parents[1]
LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


@dataclass(frozen=True)
class Variant:
    name: str
    ranks: int = 1
    skin_over_d: float = 0.5
    neigh_modify: str = "delay 0 exclude type 2 2"
    processors: str | None = None  # None: granflow's choice (ranks 1 1)


#: the first is granflow's configuration; ratios are against it
VARIANTS = (
    Variant("granflow: skin 0.5d, every 1 check yes, exclude 2 2, 1 rank"),
    Variant("skin 0.1d", skin_over_d=0.1),
    Variant("skin 0.3d", skin_over_d=0.3),
    Variant("skin 0.8d", skin_over_d=0.8),
    Variant("every 5 check yes", neigh_modify="delay 0 every 5 check yes exclude type 2 2"),
    Variant("every 10 check yes", neigh_modify="delay 0 every 10 check yes exclude type 2 2"),
    Variant("every 10 check no", neigh_modify="delay 0 every 10 check no exclude type 2 2"),
    Variant("no exclude (bed-bed pairs kept)", neigh_modify="delay 0"),
    Variant("untuned: skin 0.1d, no exclude, 1 rank", skin_over_d=0.1, neigh_modify="delay 0"),
    Variant("2 ranks, processors 2 1 1 (x)", ranks=2, processors="2 1 1"),
    Variant("2 ranks, processors 1 2 1 (y)", ranks=2, processors="1 2 1"),
)


def default_scene(mpi_ranks: int = 1):
    cfg = gconfig.load(ROOT / "config" / "config.yaml")
    point = ScenePoint(row="g24a", regime="gravity", theta=24.0, n_paper=37500,
                       n=1875, gamma=0.0, lambda_over_d=3.0)
    return scene(cfg, point, mpi_ranks=mpi_ranks)


def flowing_restart(workdir: Path) -> tuple[Path, int]:
    """A restart of the default scene 0.49 s into the flow (made once); (path, n_bed)."""
    sc = default_scene(mpi_ranks=2)
    run_dir = workdir / "restart"
    manifest = simulate(sc, run_dir, controller=FixedController(transient_time=0.0),
                        scene_name="throughput", progress_every=60.0)
    last = manifest["segments"][-1]["index"]
    return run_dir / f"seg{last:04d}.restart", int(manifest["n_bed"])


def variant_input(sc, v: Variant, restart: Path, steps: int, out: Path) -> str:
    text = liggghts_input.segment_input(
        dataclasses.replace(sc, mpi_ranks=v.ranks, neighbor_skin_over_d=v.skin_over_d),
        segment=1, restart_in=str(restart), restart_out=str(out / "end.restart"),
        atom_dump=str(out / "atoms.dump"), contact_dump=str(out / "contacts.dump"),
        segment_steps=steps, scene_name="throughput")
    text = re.sub(r"^neigh_modify .*$", f"neigh_modify    {v.neigh_modify}", text, flags=re.M)
    if v.processors:
        text = re.sub(r"^processors .*$", f"processors      {v.processors}", text, flags=re.M)
    return text


def measure(sc, v: Variant, restart: Path, steps: int, out: Path) -> tuple[float, float]:
    """(LIGGGHTS loop seconds, wall seconds of the whole call) of one variant run."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "in.liggghts").write_text(variant_input(sc, v, restart, steps, out))
    t0 = time.monotonic()
    text = liggghts_run.run("in.liggghts", out, out / "log.liggghts", ranks=v.ranks)
    wall = time.monotonic() - t0
    m = LOOP.findall(text) or LOOP.findall((out / "log.liggghts").read_text())
    return float(m[-1][0]), wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=int, default=3, help="vibration periods per run")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved repeats per variant")
    ap.add_argument("--workdir", default="/tmp/granflow-throughput")
    ap.add_argument("--only", type=int, nargs="*", help="variant indices to run (0 = granflow)")
    args = ap.parse_args()
    workdir = Path(args.workdir)
    sc = default_scene()
    t0 = time.monotonic()
    restart, n_bed = flowing_restart(workdir)
    print(f"flowing restart {restart} ({time.monotonic() - t0:.0f} s); N = {sc.n_particles} "
          f"beads + {n_bed} bed spheres, dt = {sc.dt:.4g} s, theta = {sc.theta_deg:g} deg")
    steps = args.periods * sc.steps_per_period
    chosen = [VARIANTS[i] for i in (args.only if args.only else range(len(VARIANTS)))]
    loops: dict[str, list[float]] = {v.name: [] for v in chosen}
    walls: dict[str, list[float]] = {v.name: [] for v in chosen}
    for rep in range(args.repeats):
        for i, v in enumerate(chosen):
            loop, wall = measure(sc, v, restart, steps, workdir / f"v{i}")
            loops[v.name].append(loop)
            walls[v.name].append(wall)
    ref = statistics.median(loops[chosen[0].name])
    print(f"\n{steps} steps per run, {args.repeats} interleaved repeats, median loop time; "
          f"date {time.strftime('%Y-%m-%d %H:%M')}")
    print(f"| variant | ranks | loop s | wall s | flowing particle-steps/s | vs granflow |")
    print("|---|---|---|---|---|---|")
    for v in chosen:
        loop = statistics.median(loops[v.name])
        wall = statistics.median(walls[v.name])
        rate = sc.n_particles * steps / loop
        spread = (max(loops[v.name]) - min(loops[v.name])) / loop
        print(f"| {v.name} | {v.ranks} | {loop:.2f} (±{100 * spread / 2:.0f} %) | {wall:.2f} "
              f"| {rate:.3g} | {ref / loop:.2f} |")


if __name__ == "__main__":
    main()
