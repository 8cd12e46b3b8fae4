"""LIGGGHTS throughput of two scenes: flowing particle-steps per second, before and now.

Two scenes of the quick preset (``--scenes``): ``g28``, the fast gravity flow (theta = 28 deg,
N = 1875 on a 10d x 10d base, h ~ 15d), where neighbour lists dominated, and ``v20``, the
vibration scene (theta = 20 deg, N = 3125, Gamma = 4.26); dt ~ 1e-4 s and the production dumps
(atoms every T/4, contacts every T). A flowing restart of each is made once with
granflow.run.simulate; every variant then runs the same few vibration periods from it. The first
variant is the set-up before the throughput issue (bed spheres integrated with their own mass
in the contact's effective mass and in the neighbour cutoff, torsion torque on, a still
primitive floor, text atom dumps), the second the current one (bed frozen, torsion off, the
floor mesh moving at Gamma > 0, binary dumps). Variants run interleaved (round-robin,
``--repeats`` times) so that a drift of the machine's load hits them all alike; the table
gives the median LIGGGHTS loop time, the neighbour share of the loop, the builds and the
flowing particle-steps per second per core, and the ratio to the first variant.

    .venv/bin/python benchmarks/throughput.py [--periods 4] [--repeats 3] [--workdir DIR]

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

from granflow.engine import liggghts_input, liggghts_run
from granflow.model import config as gconfig
from granflow.model import floor
from granflow.model.sweep import ScenePoint, scene
from granflow.run.rundir import segment_file
from granflow.run.simulate import FixedController, simulate

ROOT = Path(__file__).resolve().parents[1]
LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


@dataclass(frozen=True)
class Variant:
    name: str
    ranks: int = 1
    skin_over_d: float = 0.5
    neigh_modify: str = "delay 0 exclude type 2 2"
    processors: str | None = None  # None: granflow's choice (ranks 1 1)
    extra: str = ""  # input lines added after the contact model (e.g. a fix)
    before_run: str = ""  # input lines added just before the segment's run command
    #: the settings before the throughput issue: torsion torque on, a still primitive floor,
    #: text atom dumps (and no fix freeze: extra = "")
    before: bool = False


FREEZE = "fix             frz bed freeze"
#: deletes the bed spheres (bound variants only: the flow then runs on the bare floor)
NO_BED = "run             0\ndelete_atoms    group bed"

#: the first is the reference the ratios are taken against
VARIANTS = (
    Variant("before: bed not frozen, torsion on, still floor, text dumps, skin 0.5d",
            extra="", before=True),
    Variant("now: bed frozen, torsion off, moving floor, binary dumps, skin 0.5d", extra=FREEZE),
    Variant("now, skin 0.75d", skin_over_d=0.75, extra=FREEZE),
    Variant("now, skin 0.35d", skin_over_d=0.35, extra=FREEZE),
    Variant("now, binsize 0.625d", extra=FREEZE,
            neigh_modify="delay 0 exclude type 2 2\nneigh_modify    binsize BIN0.625"),
    Variant("now, 2 ranks", ranks=2, extra=FREEZE),
    Variant("before, 2 ranks", ranks=2, extra="", before=True),
    # bounds, not settings: with the bed spheres deleted no pair is larger than bead-bead, so
    # these give the most any bed representation outside the pair lists (a mesh bed) could save
    Variant("bound: no bed spheres, skin 0.5d", extra=FREEZE, before_run=NO_BED),
    Variant("bound: no bed spheres, skin 0.75d", skin_over_d=0.75, extra=FREEZE,
            before_run=NO_BED),
)

#: the scenes of the benchmark: the quick preset's fast gravity flow and a vibration scene
SCENES = {
    "g28": ScenePoint(row="g28a", regime="gravity", theta=28.0, n_paper=37500, n=1875,
                      gamma=0.0, lambda_over_d=3.0),
    "v20": ScenePoint(row="v20", regime="vibration", theta=20.0, n_paper=62500, n=3125,
                      gamma=4.26, lambda_over_d=3.0),
    "g24": ScenePoint(row="g24a", regime="gravity", theta=24.0, n_paper=37500, n=1875,
                      gamma=0.0, lambda_over_d=3.0),
}


def bench_scene(key: str, mpi_ranks: int = 1):
    cfg = gconfig.load(ROOT / "config" / "config.yaml")
    return scene(cfg, SCENES[key], mpi_ranks=mpi_ranks)


def flowing_restart(sc, workdir: Path) -> tuple[Path, int]:
    """A restart of ``sc`` two segments into the flow (made once); (path, n_bed)."""
    run_dir = workdir / "restart"
    manifest = simulate(dataclasses.replace(sc, mpi_ranks=2), run_dir,
                        controller=FixedController(transient_time=0.49),
                        scene_name="throughput", progress_every=60.0)
    last = manifest["segments"][-1]["index"]
    return run_dir / segment_file(last, "restart"), int(manifest["n_bed"])


def variant_input(sc, v: Variant, restart: Path, steps: int, out: Path) -> str:
    sc = dataclasses.replace(sc, mpi_ranks=v.ranks, neighbor_skin_over_d=v.skin_over_d)
    if v.before:
        sc = dataclasses.replace(
            sc, material=dataclasses.replace(sc.material, torsion_torque=True),
            vibration=dataclasses.replace(sc.vibration, floor="still"))
    text = liggghts_input.segment_input(
        sc, segment=1, restart_in=str(restart), restart_out=str(out / "end.restart"),
        atom_dump=str(out / ("atoms.dump" if v.before else "atoms.bin")),
        contact_dump=str(out / "contacts.dump"),
        segment_steps=steps, scene_name="throughput")
    text = re.sub(r"^neigh_modify .*$", f"neigh_modify    {v.neigh_modify}", text, flags=re.MULTILINE)
    text = re.sub(r"BIN([0-9.]+)", lambda m: f"{float(m.group(1)) * sc.d:.6g}", text)
    text = re.sub(r"^fix +frz bed freeze\n", "", text, flags=re.MULTILINE)
    if v.extra:
        text = text.replace("\nfix             gravity ", f"\n{v.extra}\nfix             gravity ", 1)
    if v.before_run:
        runs = list(re.finditer(r"^run +\S+.*$", text, flags=re.MULTILINE))
        text = text[:runs[-1].start()] + v.before_run + "\n" + text[runs[-1].start():]
    if v.processors:
        text = re.sub(r"^processors .*$", f"processors      {v.processors}", text, flags=re.MULTILINE)
    return text


TIMING = re.compile(r"^(Pair|Neigh|Comm|Outpt|Other|Modify)\s+time \(%\) = ([0-9.eE+-]+)", re.MULTILINE)


def measure(sc, v: Variant, restart: Path, steps: int, out: Path) -> dict[str, float]:
    """Loop seconds, wall seconds, neighbour share and builds of one variant run."""
    out.mkdir(parents=True, exist_ok=True)
    (out / floor.STL_NAME).write_text(floor.stl_text(sc.lx, sc.ly, sc.d))  # if it is used
    (out / "in.liggghts").write_text(variant_input(sc, v, restart, steps, out))
    t0 = time.monotonic()
    text = liggghts_run.run("in.liggghts", out, out / "log.liggghts", ranks=v.ranks)
    wall = time.monotonic() - t0
    log = (out / "log.liggghts").read_text()
    m = LOOP.findall(text) or LOOP.findall(log)
    loop = float(m[-1][0])
    parts = {k: float(x) for k, x in TIMING.findall(log)}
    builds = re.findall(r"Neighbor list builds = (\d+)", log)
    return {"loop": loop, "wall": wall, "neigh": parts.get("Neigh", float("nan")) / loop,
            "builds": float(builds[-1]) if builds else float("nan")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=int, default=3, help="vibration periods per run")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved repeats per variant")
    ap.add_argument("--workdir", default="/tmp/granflow-throughput")
    ap.add_argument("--scenes", nargs="*", default=["g28", "v20"], choices=sorted(SCENES))
    ap.add_argument("--only", type=int, nargs="*", help="variant indices to run (0 = before)")
    args = ap.parse_args()
    workdir = Path(args.workdir)
    chosen = [VARIANTS[i] for i in (args.only if args.only else range(len(VARIANTS)))]
    prepared = {}
    for key in args.scenes:
        sc = bench_scene(key)
        t0 = time.monotonic()
        restart, n_bed = flowing_restart(sc, workdir / key)
        prepared[key] = (sc, restart)
        print(f"{key}: flowing restart {restart} ({time.monotonic() - t0:.0f} s); "
              f"N = {sc.n_particles} beads + {n_bed} bed spheres, dt = {sc.dt:.4g} s, "
              f"theta = {sc.theta_deg:g} deg, Gamma = {sc.vibration.gamma:g}")
    runs: dict[tuple[str, str], list[dict[str, float]]] = {}
    for rep in range(args.repeats):  # interleaved: a drift of the load hits every variant
        for key, (sc, restart) in prepared.items():
            steps = args.periods * sc.steps_per_period
            for i, v in enumerate(chosen):
                r = measure(sc, v, restart, steps, workdir / key / f"v{i}")
                runs.setdefault((key, v.name), []).append(r)
    print(f"\n{args.periods} vibration periods per run, {args.repeats} interleaved repeats, "
          f"median loop time; date {time.strftime('%Y-%m-%d %H:%M')}")
    for key, (sc, _) in prepared.items():
        steps = args.periods * sc.steps_per_period
        ref = statistics.median(r["loop"] for r in runs[(key, chosen[0].name)])
        print(f"\n{key}: theta = {sc.theta_deg:g} deg, N = {sc.n_particles}, "
              f"Gamma = {sc.vibration.gamma:g}, {steps} steps")
        print("| variant | ranks | loop s | Neigh share | builds | flowing particle-steps/s "
              "per core | vs before (per core) |")
        print("|---|---|---|---|---|---|---|")
        for v in chosen:
            rs = runs[(key, v.name)]
            loop = statistics.median(r["loop"] for r in rs)
            spread = (max(r["loop"] for r in rs) - min(r["loop"] for r in rs)) / loop
            neigh = statistics.median(r["neigh"] for r in rs)
            builds = statistics.median(r["builds"] for r in rs)
            rate = sc.n_particles * steps / loop / v.ranks
            print(f"| {v.name} | {v.ranks} | {loop:.2f} (±{100 * spread / 2:.0f} %) | "
                  f"{100 * neigh:.0f} % | {builds:.0f} | {rate:.3g} | "
                  f"{ref / loop / v.ranks:.2f} |")


if __name__ == "__main__":
    main()
