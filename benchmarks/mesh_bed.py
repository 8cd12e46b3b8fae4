"""A mesh bed against the sphere bed: contact law, LIGGGHTS throughput and the flow (issue 13).

The bed spheres (lambda = 3d) as triangulated icospheres (granflow.studies.mesh_bed, ``fix
mesh/surface`` + ``fix wall/gran ... mesh``) instead of frozen type-2 atoms, whose radius sets
every pair's neighbour cutoff. Three parts (``--parts``):

``drop``
    One bead thrown head-on (no gravity) at a bed sphere: the frozen atom sphere
    (granflow.engine.collision, ``bed_diameter``), a flat primitive wall (R* = R_b, the law a
    mesh facet gives), and the mesh sphere in ``--orientations`` random orientations (the bead
    meets a face, an edge or a vertex). Restitution along the line of approach, contact time
    (overlap to the nearest facet, computed here from the recorded centre), deflection; at the
    scene's dt and at 1e-6 s.
``speed``
    The g28 scene's flowing restart (benchmarks/throughput.py, cached in
    /tmp/granflow-throughput/g28/restart), ``--periods`` periods per run, interleaved
    ``--repeats`` times: the reference set-up before issue 13, the current set-up (sphere bed
    frozen) at skin 0.5d / 0.75d, the mesh bed (bed atoms deleted, mesh added) at skin 0.5d /
    0.75d for every ``--subdivisions``, and the no-bed bound at 0.75d.
``flow``
    The flow over ``--flow-periods`` periods from the same restart: sphere bed and mesh bed,
    each with ``--seeds`` (seed 0 = the restart as is, seed k > 0 = every bead's velocity
    kicked by a random 1e-4 m/s, normal per component, which decorrelates the chaotic flow:
    the run-to-run noise). Mean bead v_x, contacts per bead (bead-bead, bead-bed, bead-floor,
    from the positions: overlap > 0; for the mesh the distance to the nearest facet) and the
    bulk packing fraction in [lambda + 2d, lambda + 10d], averaged over the second half.

    .venv/bin/python benchmarks/mesh_bed.py [--parts drop speed flow] [--subdivisions 2]
"""

from __future__ import annotations

import argparse
import math
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from granflow.engine import collision, liggghts_run
from granflow.model import contact, floor
from granflow.reduce.profiles import slice_volumes
from granflow.studies import mesh_bed

sys.path.insert(0, str(Path(__file__).resolve().parent))
import throughput  # noqa: E402  (benchmarks/throughput.py: the g28 scene, restart, measure)

#: LIGGGHTS wants random seeds that are primes > 10000
PRIMES = (10007, 10009, 10037, 10039, 10061, 10067, 10069, 10079, 10091, 10093, 10099, 10103,
          10111, 10133, 10139)
MODEL = "model hertz tangential history rolling_friction cdt"


# ---- drop: one bead on one bed sphere ---------------------------------------------------

def mesh_collision_input(material, dt: float, speed: float, bed_diameter: float,
                         approach_steps: float) -> str:
    """The atom-sphere collision input of granflow.engine.collision with the frozen sphere
    replaced by the mesh of :data:`mesh_bed.STL_NAME` (centred at the origin); records the
    bead's centre and velocity every step."""
    text = collision.render_input(material, dt, speed, approach_steps=approach_steps,
                                  bed_diameter=bed_diameter)
    text = text.replace("create_atoms    2 single 0.0 0.0 0.0 units box\n", "")
    for line in (f"set             atom 2 diameter {bed_diameter!r}\n",
                 "group           bedsphere id 2\n", "fix             frz bedsphere freeze\n"):
        assert line in text, line
        text = text.replace(line, "")
    text = re.sub(r"^# no wall: .*$", mesh_bed.wall_lines(MODEL, group="all"), text,
                  flags=re.M)
    text = re.sub(r"^fix +record .*$",
                  'fix             record all print 1 "${it} ${x1} ${y1} ${z1} ${vx1} ${vy1} '
                  '${vz1}" file collision.txt screen no title "step x y z vx vy vz"',
                  text, flags=re.M)
    text = re.sub(r"^variable +overlap .*\n^variable +vn .*$",
                  "\n".join(f"variable        {k}1 equal {k}[1]"
                            for k in ("x", "y", "z", "vx", "vy", "vz")), text, flags=re.M)
    return text


def mesh_drop(material, dt: float, speed: float, bed_diameter: float, subdivisions: int,
              seed: int, approach_steps: float = 10.5) -> dict:
    """One head-on throw at the mesh sphere rotated at random (``seed``)."""
    v, f = mesh_bed.icosphere(subdivisions)
    rot = Rotation.random(random_state=seed).as_matrix()
    tri = (bed_diameter / 2) * (v @ rot.T)[f]
    # shift the mesh along z so that the bead, coming down the z axis, touches it when its
    # centre is at z = R_lambda + R_b, as for the atom sphere (bisection on the distance)
    lo, hi = 0.5 * bed_diameter, bed_diameter + 2 * material.radius
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if mesh_bed.distance_to_mesh(np.array([[0.0, 0.0, mid]]), tri)[0] > material.radius:
            hi = mid
        else:
            lo = mid
    tri = tri + np.array([0.0, 0.0, bed_diameter / 2 + material.radius - 0.5 * (lo + hi)])
    with tempfile.TemporaryDirectory(prefix="granflow-meshdrop-") as tmp:
        w = Path(tmp)
        (w / mesh_bed.STL_NAME).write_text(mesh_bed.stl_text(tri))
        (w / "collision.in").write_text(
            mesh_collision_input(material, dt, speed, bed_diameter, approach_steps))
        liggghts_run.run("collision.in", w, w / "log.liggghts")
        rec = np.loadtxt(w / "collision.txt", comments=("#", "step"), ndmin=2)
    near = rec[:, 3] < bed_diameter / 2 + material.radius * 1.5
    dist = np.full(len(rec), np.inf)
    dist[near] = mesh_bed.distance_to_mesh(rec[near, 1:4], tri)
    overlap = material.radius - dist
    res = collision.analyse(np.column_stack([rec[:, 0], np.where(np.isinf(overlap), -1.0,
                                                                 overlap), rec[:, 6]]),
                            dt, speed, wall=True)
    vxy = math.hypot(rec[-1, 4], rec[-1, 5])
    # triangles within reach at the deepest step: an upper bound of the contacts LIGGGHTS
    # sums (a shared edge or corner is active in one of its triangles only)
    deepest = rec[int(np.argmax(overlap)), 1:4]
    q = mesh_bed.closest_points(deepest[None, :], tri)
    reach = int((np.linalg.norm(q - deepest, axis=-1) < material.radius).sum())
    return {"e": res.restitution, "facets": reach, "tc": res.contact_time,
            "steps": res.steps_in_contact,
            "deflection_deg": math.degrees(math.atan2(vxy, rec[-1, 6]))}


def drop_part(sc, subdivisions: list[int], orientations: int) -> list[str]:
    m, lam = sc.material, sc.bed_diameter
    out = ["| dt (s) | v (m/s) | target | e | e spread | t_c (ms) | t_c / sphere's | "
           "deflection (deg) | triangles within reach at the deepest step |",
           "|---|---|---|---|---|---|---|---|---|"]
    for dt in (sc.dt, 1e-6):
        for speed in (0.1, 1.0):
            ref = collision.measure_restitution(m, dt, speed, bed_diameter=lam)
            wall = collision.measure_restitution(m, dt, speed, wall=True)
            ideal = contact.damped_hertz_collision(m, speed, wall=True)
            out.append(f"| {dt:.3g} | {speed:g} | atom sphere (R* = R_b R_l/(R_b+R_l)) | "
                       f"{ref.restitution:.3f} | - | {1e3 * ref.contact_time:.3f} | 1 | 0 | - |")
            out.append(f"| {dt:.3g} | {speed:g} | flat wall (R* = R_b) | {wall.restitution:.3f}"
                       f" | - | {1e3 * wall.contact_time:.3f} | "
                       f"{wall.contact_time / ref.contact_time:.3f} | 0 | 1 |")
            for sub in subdivisions:
                rs = []
                for seed in range(orientations):
                    try:
                        rs.append(mesh_drop(m, dt, speed, lam, sub, seed))
                    except collision.CollisionError as err:
                        print(f"sub {sub} dt {dt:g} v {speed:g} orientation {seed}: {err}")
                if not rs:
                    continue
                e = np.array([r["e"] for r in rs])
                tc = np.array([r["tc"] for r in rs])
                defl = np.array([r["deflection_deg"] for r in rs])
                facets = np.array([r["facets"] for r in rs])
                out.append(f"| {dt:.3g} | {speed:g} | mesh sphere, {20 * 4**sub} facets, "
                           f"{orientations} orientations | {e.mean():.3f} | "
                           f"{e.min():.3f}-{e.max():.3f} ({len(rs)} ok) | {1e3 * tc.mean():.3f} | "
                           f"{tc.mean() / ref.contact_time:.3f} | {defl.mean():.1f} "
                           f"(max {defl.max():.1f}) | {facets.mean():.1f} ({facets.min()}-"
                           f"{facets.max()}) |")
            print("\n".join(out[-2 - len(subdivisions):]), flush=True)
            del ideal
    ratio = mesh_bed.effective_radius_ratio(m.radius, lam / 2)
    out.append(f"\nR*(wall) / R*(sphere) = {ratio:.4f}: Hertz stiffness sqrt = "
               f"{math.sqrt(ratio):.4f} times the sphere's, contact time ratio^(-1/5) = "
               f"{ratio ** -0.2:.4f}")
    return out


# ---- the g28 flow with a mesh bed -------------------------------------------------------

def bed_centres(restart_dir: Path) -> np.ndarray:
    """Bed sphere centres (n, 3) from the restart's initial.data (atoms of type 2)."""
    rows, on = [], False
    for line in (restart_dir / "initial.data").read_text().splitlines():
        if line.strip() == "Atoms":
            on = True
            continue
        w = line.split()
        if on and len(w) >= 7 and w[1] == "2":
            rows.append([float(w[4]), float(w[5]), float(w[6])])
    return np.asarray(rows)


def mesh_variant(name: str, skin: float, extra_before_run: str = "") -> throughput.Variant:
    return throughput.Variant(
        name, skin_over_d=skin, extra=throughput.FREEZE,
        before_run=(throughput.NO_BED + "\n" + mesh_bed.wall_lines(MODEL)
                    + ("\n" + extra_before_run if extra_before_run else "")))


def bed_stl(sc, centres: np.ndarray, subdivisions: int) -> str:
    r_bed = sc.bed_diameter / 2
    z_low = mesh_bed.lowest_contact_z(float(centres[0, 2]), r_bed, sc.d / 2)
    # keep every triangle that reaches within a bead radius of the lowest touchable point
    tri = mesh_bed.bed_triangles(centres[:, 0], centres[:, 1], centres[:, 2], r_bed,
                                 sc.lx, sc.ly, subdivisions, z_min=z_low - sc.d / 2)
    return mesh_bed.stl_text(tri)


def speed_part(sc, restart: Path, centres, subdivisions, periods: int, repeats: int,
               workdir: Path) -> list[str]:
    V = throughput.Variant
    variants: list[tuple[V, int | None]] = [
        (throughput.VARIANTS[0], None),
        (throughput.VARIANTS[1], None),
        (throughput.VARIANTS[2], None)]
    for sub in subdivisions:
        for skin in (0.5, 0.75):
            variants.append((mesh_variant(f"mesh bed, {20 * 4**sub} facets/sphere, skin "
                                          f"{skin:g}d", skin), sub))
    variants.append((throughput.VARIANTS[8], None))
    steps = periods * sc.steps_per_period
    runs: dict[str, list[dict]] = {}
    ntri = {}
    for rep in range(repeats):
        for i, (v, sub) in enumerate(variants):
            out = workdir / f"speed{i}"
            out.mkdir(parents=True, exist_ok=True)
            if sub is not None:
                text = bed_stl(sc, centres, sub)
                ntri[sub] = text.count("facet normal")
                (out / mesh_bed.STL_NAME).write_text(text)
            r = throughput.measure(sc, v, restart, steps, out)
            parts = dict((k, float(x)) for k, x in
                         throughput.TIMING.findall((out / "log.liggghts").read_text()))
            r["pair"] = parts.get("Pair", float("nan")) / r["loop"]
            r["other"] = parts.get("Other", float("nan")) / r["loop"]
            runs.setdefault(v.name, []).append(r)
            print(f"rep {rep} {v.name}: loop {r['loop']:.2f} s, Neigh {100 * r['neigh']:.0f} %"
                  f", builds {r['builds']:.0f}", flush=True)
    ref = statistics.median(r["loop"] for r in runs[variants[0][0].name])
    out = [f"{steps} steps ({periods} periods), {repeats} interleaved repeats, median; "
           f"triangles in the STL: " + ", ".join(f"{20 * 4**s}/sphere -> {n}"
                                                 for s, n in ntri.items()),
           "| variant | loop s | spread | Neigh | Pair | Other (fixes) | builds | flowing "
           "particle-steps/s per core | vs before |", "|---|---|---|---|---|---|---|---|---|"]
    for v, _ in variants:
        rs = runs[v.name]
        loop = statistics.median(r["loop"] for r in rs)
        spread = (max(r["loop"] for r in rs) - min(r["loop"] for r in rs)) / loop
        med = {k: statistics.median(r[k] for r in rs) for k in ("neigh", "builds", "pair",
                                                                  "other")}
        out.append(f"| {v.name} | {loop:.2f} | ±{50 * spread:.0f} % | {100 * med['neigh']:.0f} %"
                   f" | {100 * med['pair']:.0f} % | {100 * med['other']:.0f} % | "
                   f"{med['builds']:.0f} | {sc.n_particles * steps / loop:.3g} | "
                   f"{ref / loop:.2f} |")
    return out


# ---- flow observables ---------------------------------------------------------------------

def flow_input(sc, v: throughput.Variant, restart: Path, steps: int, out: Path, seed: int,
               every: int) -> str:
    text = throughput.variant_input(sc, v, restart, steps, out)
    text = re.sub(r"^dump +atoms .*$",
                  f"dump            atoms flow custom {every} {out / 'flow.dump'} id x y z vx vy "
                  "vz\ndump_modify     atoms sort id", text, flags=re.M)
    text = re.sub(r"^dump +contacts .*$", "# no contact dump", text, flags=re.M)
    if seed:
        runs = list(re.finditer(r"^run +\S+.*$", text, flags=re.M))
        kick = "".join(f"variable        p{k} atom v{k}+1e-4*normal(0.0,1.0,"
                       f"{PRIMES[3 * seed + i]})\n" for i, k in enumerate("xyz"))
        text = (text[:runs[-1].start()] + kick
                + "velocity        flow set v_px v_py v_pz units box\n" + text[runs[-1].start():])
    return text


def read_frames(path: Path):
    """(step, array (n, 7): id x y z vx vy vz) per frame of a text custom dump."""
    lines = path.read_text().splitlines()
    i, frames = 0, []
    while i < len(lines):
        step = int(lines[i + 1])
        n = int(lines[i + 3])
        data = np.array([ln.split() for ln in lines[i + 9:i + 9 + n]], dtype=float)
        frames.append((step, data))
        i += 9 + n
    return frames


def frame_observables(sc, data: np.ndarray, centres: np.ndarray, tri_local) -> dict:
    """Mean v_x, contacts per bead (pairs counted for both beads), bulk phi of one frame."""
    d, r, lam = sc.d, sc.d / 2, sc.bed_diameter
    pos = data[:, 1:4].copy()
    n = len(pos)
    pos[:, 0] %= sc.lx
    pos[:, 1] %= sc.ly
    zspan = pos[:, 2].max() + 10 * d
    tree = cKDTree(np.column_stack([pos[:, :2], pos[:, 2] - pos[:, 2].min()]),
                   boxsize=[sc.lx, sc.ly, 1e6 * zspan])
    pairs = tree.query_pairs(d, output_type="ndarray")
    bb = 2 * len(pairs) / n
    # bead-bed: minimum image to each bed centre
    dx = pos[:, None, :] - centres[None, :, :]
    dx[..., 0] -= sc.lx * np.round(dx[..., 0] / sc.lx)
    dx[..., 1] -= sc.ly * np.round(dx[..., 1] / sc.ly)
    dist = np.linalg.norm(dx, axis=-1)
    if tri_local is None:
        bed = int((dist < r + lam / 2).sum())
    else:
        bed = 0
        for i, j in zip(*np.nonzero(dist < r + lam / 2 + 1e-9)):
            bed += int(mesh_bed.distance_to_mesh(dx[i, j][None, :], tri_local)[0] < r)
    floor = int((pos[:, 2] < r).sum())
    z0, z1 = lam + 2 * d, lam + 10 * d
    bins, vol = slice_volumes(pos[:, 2], r, z0, z1 - z0)
    phi = vol[bins == 0].sum() / (sc.lx * sc.ly * (z1 - z0))
    return {"vx": float(data[:, 4].mean()), "z_bb": bb, "z_bed": bed / n,
            "z_floor": floor / n, "z": bb + (bed + floor) / n, "phi": float(phi)}


def flow_part(sc, restart: Path, centres, subdivisions: list[int], periods: int, seeds: int,
              workdir: Path) -> list[str]:
    steps = periods * sc.steps_per_period
    every = sc.steps_per_period
    r_bed = sc.bed_diameter / 2
    setups = [("sphere bed (current, skin 0.75d)", throughput.VARIANTS[2], None)]
    tri_local = {}
    for sub in subdivisions:
        v_all, f_all = mesh_bed.icosphere(sub)
        tri_local[sub] = r_bed * v_all[f_all]  # a bed sphere about its centre: contact count
        setups.append((f"mesh bed ({20 * 4**sub} facets, skin 0.75d)",
                       mesh_variant("mesh", 0.75), sub))
    rows, series = [], {}
    for seed in range(seeds):  # interleaved
        for name, v, sub in setups:
            out = workdir / f"flow-{'sphere' if sub is None else f'mesh{sub}'}-s{seed}"
            out.mkdir(parents=True, exist_ok=True)
            if sub is not None:
                (out / mesh_bed.STL_NAME).write_text(bed_stl(sc, centres, sub))
            (out / floor.STL_NAME).write_text(
                floor.stl_text(sc.lx, sc.ly, sc.d))
            (out / "in.liggghts").write_text(flow_input(sc, v, restart, steps, out, seed, every))
            t0 = time.monotonic()
            liggghts_run.run("in.liggghts", out, out / "log.liggghts")
            wall = time.monotonic() - t0
            frames = read_frames(out / "flow.dump")
            obs = [frame_observables(sc, data, centres, tri_local.get(sub))
                   for _, data in frames]
            series[(name, seed)] = obs
            half = obs[len(obs) // 2:]
            mean = {k: float(np.mean([o[k] for o in half])) for k in obs[0]}
            rows.append((name, seed, mean, wall))
            print(f"{name} seed {seed}: {wall:.0f} s wall; " + ", ".join(
                f"{k} {x:.4g}" for k, x in mean.items()), flush=True)
    t_half = steps * sc.dt / 2
    out = [f"{steps} steps = {steps * sc.dt:.2f} s from the restart, frames every period "
           f"({every} steps), means over the last {t_half:.2f} s",
           "| bed | seed | mean v_x (m/s) | contacts/bead | bead-bead | bead-bed | bead-floor "
           "| phi bulk | wall s |", "|---|---|---|---|---|---|---|---|---|"]
    for name, seed, m, wall in rows:
        out.append(f"| {name} | {seed} | {m['vx']:.4f} | {m['z']:.3f} | {m['z_bb']:.3f} | "
                   f"{m['z_bed']:.4f} | {m['z_floor']:.4f} | {m['phi']:.4f} | {wall:.0f} |")
    out.append("\nv_x per period (first seed): " + "; ".join(
        f"{name}: " + " ".join(f"{o['vx']:.3f}" for o in series[(name, 0)][::4])
        for name, _, _ in setups))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", nargs="+", default=["drop", "speed", "flow"],
                    choices=["drop", "speed", "flow"])
    ap.add_argument("--subdivisions", type=int, nargs="+", default=[2])
    ap.add_argument("--orientations", type=int, default=6)
    ap.add_argument("--periods", type=int, default=3, help="periods per speed run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--flow-periods", type=int, default=80)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--workdir", default="/tmp/granflow-meshbed")
    ap.add_argument("--restart-workdir", default="/tmp/granflow-throughput")
    args = ap.parse_args()
    sc = throughput.bench_scene("g28")
    workdir = Path(args.workdir)
    report = [f"date {time.strftime('%Y-%m-%d %H:%M')} UTC; g28: theta = {sc.theta_deg:g} deg, "
              f"N = {sc.n_particles}, dt = {sc.dt:.4g} s, lambda = {sc.bed_diameter:g} m"]
    if "drop" in args.parts:
        report += ["\n## drop"] + drop_part(sc, args.subdivisions, args.orientations)
    if {"speed", "flow"} & set(args.parts):
        restart, n_bed = throughput.flowing_restart(sc, Path(args.restart_workdir) / "g28")
        centres = bed_centres(restart.parent)
        assert len(centres) == n_bed, (len(centres), n_bed)
        if "speed" in args.parts:
            report += ["\n## speed"] + speed_part(sc, restart, centres, args.subdivisions,
                                                  args.periods, args.repeats, workdir)
        if "flow" in args.parts:
            report += ["\n## flow"] + flow_part(sc, restart, centres, args.subdivisions,
                                                args.flow_periods, args.seeds, workdir)
    print("\n".join(report))


if __name__ == "__main__":
    main()
