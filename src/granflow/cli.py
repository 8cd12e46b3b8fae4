"""The ``granflow`` command line: inspect scenes and reduce dumps outside the workflow."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from granflow import __version__


def _cmd_scene(args: argparse.Namespace) -> int:
    from granflow import config as gconfig
    from granflow import liggghts_input, sweep

    cfg = gconfig.load(args.config)
    points = {p.name: p for p in sweep.points(cfg)}
    if args.list or not args.scene:
        print("\n".join(points))
        return 0
    if args.scene not in points:
        print(f"granflow scene: no scene {args.scene!r} in {args.config}; run with --list",
              file=sys.stderr)
        return 2
    point = points[args.scene]
    scene = sweep.scene(cfg, point, mpi_ranks=1)
    out = Path(args.output or Path("scene") / point.name)
    info = liggghts_input.write_scene_files(scene, out, point.name)
    seg = liggghts_input.segment_input(
        scene, segment=1, restart_in="settled.restart", restart_out="seg0001.restart",
        atom_dump="seg0001.dump", contact_dump="seg0001.contacts",
        segment_steps=scene.steps(scene.timing.segment_time), scene_name=point.name)
    (out / "seg0001.in").write_text(seg)
    print(f"wrote {out}/settle.in, seg0001.in, initial.data, scene.json: {info['n_bed']} bed "
          f"spheres (coverage {info['bed_coverage']:.3f}), {scene.n_particles} beads, "
          f"dt = {scene.dt:.4g} s; run: cd {out} && liggghts -in settle.in && "
          f"liggghts -in seg0001.in")
    return 0


def _cmd_reduce(args: argparse.Namespace) -> int:
    from granflow import profiles, provenance
    from granflow.dump import iter_snapshots

    first = next(iter_snapshots(args.dumps))
    r = first["radius"]
    flow = r if args.bed_type is None else r[first["type"] != args.bed_type]
    d = 2 * float(sorted(flow)[len(flow) // 2])
    z0 = args.z0 if args.z0 is not None else 0.0
    width = args.width if args.width is not None else d / 2
    ds = profiles.depth_profiles(args.dumps, args.contacts or None, z0=z0, bin_width=width,
                                 density=args.density, dt=args.dt, d=d,
                                 bed_type=args.bed_type, n_bed=args.n_bed,
                                 bed_diameter=args.bed_diameter)
    ds.attrs.update(granflow_version=__version__, source_dumps=" ".join(args.dumps))
    provenance.write_dataset(ds, args.output)
    print(f"wrote {args.output}: {ds.sizes['z']} bins of {width:.4g} m from z0 = {z0:.4g} m, "
          f"{ds.attrs.get('n_samples')} snapshots, bead diameter {d:.4g} m")
    return 0


def _parse_override(text: str) -> dict:
    """``a.b=v`` -> {"a": {"b": v}}, the value read as YAML (numbers, lists, booleans)."""
    import yaml

    key, sep, value = text.partition("=")
    if not sep or not key:
        raise ValueError(f"--config-override {text!r}: expected key=value, e.g. timing.dt=5.0e-5")
    out: dict = {}
    node = out
    parts = key.split(".")
    for part in parts[:-1]:
        node = node.setdefault(part, {})
    node[parts[-1]] = yaml.safe_load(value)
    return out


def _cmd_estimate(args: argparse.Namespace) -> int:
    from granflow import config as gconfig
    from granflow import cost

    overrides: dict = {}
    for text in args.config_override or []:
        overrides = gconfig.deep_merge(overrides, _parse_override(text))
    cfg = gconfig.load(args.config, overrides=overrides)
    throughput = args.throughput or cost.THROUGHPUT_1RANK
    estimates = [cost.estimate(cfg, bound, throughput) for bound in cost.BOUNDS]
    print(cost.format_estimate(cfg, estimates, cores=args.cores))
    return 0


def _cmd_headline(args: argparse.Namespace) -> int:
    import subprocess

    from granflow import report

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True).stdout.strip() or "unknown"
    print(report.headline(args.results, args.docs, commit=commit, fidelity=args.fidelity))
    return 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="granflow", description=__doc__)
    ap.add_argument("--version", action="version", version=f"granflow {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

    sc = sub.add_parser("scene", help="write the LIGGGHTS input and bed of one scene")
    sc.add_argument("config", help="config file, e.g. config/config.yaml")
    sc.add_argument("scene", nargs="?", help="scene name, e.g. theta~24/N~625/gamma~0/dl~0.333")
    sc.add_argument("-o", "--output", help="directory (default scene/<name>)")
    sc.add_argument("--list", action="store_true", help="list the scenes of the config")
    sc.set_defaults(func=_cmd_scene)

    rd = sub.add_parser("reduce", help="depth profiles of any LIGGGHTS dumps")
    rd.add_argument("dumps", nargs="+", help="dump custom files (type x y z vx vy vz radius)")
    rd.add_argument("-o", "--output", required=True, help="profiles.nc to write")
    rd.add_argument("--contacts", nargs="*", help="dump local files of pair/gran/local")
    rd.add_argument("--z0", type=float, help="bed top (m), z is measured from it (default 0)")
    rd.add_argument("--width", type=float, help="bin width (m), default d/2")
    rd.add_argument("--bed-type", type=int, help="atom type of the bed, excluded")
    rd.add_argument("--n-bed", type=int, default=0, help="contact ids <= this are bed atoms")
    rd.add_argument("--bed-diameter", type=float, help="bed sphere diameter (m)")
    rd.add_argument("--density", type=float, default=2500.0, help="kg/m^3 (default 2500)")
    rd.add_argument("--dt", type=float, default=1.0, help="time step (s) for the time axis")
    rd.set_defaults(func=_cmd_reduce)

    hl = sub.add_parser("headline", help="README thumbnails and fit table from a finished run")
    hl.add_argument("--results", default="results")
    hl.add_argument("--docs", default="docs")
    hl.add_argument("--fidelity", default="quick", help="the preset that made the results")
    hl.set_defaults(func=_cmd_headline)

    es = sub.add_parser("estimate", help="predicted core-hours per rule of a config")
    es.add_argument("config", help="config file, e.g. config/config.yaml")
    es.add_argument("--config-override", action="append", metavar="KEY=VALUE",
                    help="override one key, e.g. fidelity=smoke or timing.dt=5.0e-5 "
                         "(repeatable)")
    es.add_argument("--throughput", type=float,
                    help="flowing particle-steps per second on one rank "
                         "(default: granflow.cost.THROUGHPUT_1RANK)")
    es.add_argument("--cores", type=int, default=2, help="cores for the wall-time line")
    es.set_defaults(func=_cmd_estimate)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (ValueError, OSError) as err:
        print(f"granflow {args.command}: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
