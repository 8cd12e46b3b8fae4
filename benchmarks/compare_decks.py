"""The LIGGGHTS input decks of two source trees, compared byte for byte.

For every scene of the config, every h_stop case (its fresh starting probe and a thinned
probe restarted from it), every ablation variant's scenes and probes, and every convergence
job (scenes, h_stop probes, the restitution decks), each tree's own
:func:`granflow.run.simulate.simulate` writes its run directory with a stand-in for LIGGGHTS
that writes the files a deck asks for, empty (nothing is simulated: a second or so a scene).
Every deck and data file it writes (``*.in``, ``initial.data``, ``floor.stl``, ``scene.json``,
``bed.json``) is then compared between the trees.

    .venv/bin/python benchmarks/compare_decks.py --tree /work/base --tree . [--out DIR]

Each tree writes with its own ``src`` (run in a subprocess with ``PYTHONPATH=<tree>/src``) and
the config of the first tree's ``config/config.yaml`` unless ``--config`` is given. Prints
one line per differing file and a summary; exits 1 if any file differs or is missing.
"""

from __future__ import annotations

import argparse
import filecmp
import json
import os
import re
import subprocess
import sys
from pathlib import Path

#: the files of a run directory that are LIGGGHTS' input (or say what it runs)
DECK_FILES = re.compile(r"(\.in|\.data|\.stl|^scene\.json|^bed\.json)$")


def _runs(config):
    """(directory name, scene, scene name, starts from) of every run to write: ``starts from``
    names the run whose last restart a thinned h_stop probe continues (else None)."""
    from granflow.model import sweep
    from granflow.model.scene import Scene
    from granflow.studies import ablation, convergence

    def probes(cfg, case, prefix):
        params = sweep.hstop_scene_params(cfg, case)
        n_min, n_max = sweep.hstop_range(cfg)
        ranks = sweep.hstop_ranks(cfg)
        first = f"{prefix}/{case.name}/n~{n_max}"
        yield first, Scene.from_dict({**params, "n_particles": n_max, "mpi_ranks": ranks}), \
            "hstop probe", None
        n = (n_min + n_max) // 2
        yield f"{prefix}/{case.name}/n~{n}", Scene.from_dict(
            {**params, "n_particles": n, "mpi_ranks": ranks}), "hstop probe", first

    for p in sweep.points(config):
        yield f"scene/{p.name}", sweep.scene(config, p, sweep.ranks(config, p.n)), p.name, None
    for case in sweep.hstop_cases(config):
        yield from probes(config, case, "hstop")
    for v in ablation.variants(config):
        cfg = ablation.variant_config(config, v)
        for p in ablation.scene_points(config, v):
            yield (f"ablation/{v.id}/{p.name}", sweep.scene(cfg, p, sweep.ranks(cfg, p.n)),
                   p.name, None)
        for case in ablation.hstop_cases(config, v):
            yield from probes(cfg, case, f"ablation/{v.id}/hstop")
    for job in convergence.jobs(config):
        if job.kind in ("gravity", "vibration", "short"):
            yield f"convergence/{job.name}", convergence.job_scene(config, job), job.name, None
        elif job.kind == "hstop":
            cfg = convergence.study_config(config, job.dt, job.base_over_d)
            c = config["convergence"]
            case = sweep.HStopCase(theta=float(c["hstop"]["theta"]),
                                   gamma=float(c["hstop"]["gamma"]),
                                   lambda_over_d=float(c["lambda_over_d"]))
            yield from probes(cfg, case, f"convergence/{job.name}")


def write(config_file: Path, out: Path) -> int:
    """Write every run directory's decks under ``out`` with the granflow on the path."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from helpers import fake_liggghts  # the tests' stand-in for LIGGGHTS

    from granflow.engine import collision, liggghts_run, verify
    from granflow.model import config as gconfig
    from granflow.model.material import Material
    from granflow.run import simulate as gsim
    from granflow.run.rundir import last_segment

    liggghts_run.run = fake_liggghts
    liggghts_run.version = lambda: "fake"
    gsim._verify_segment = lambda *args, **kwargs: None
    verify.check_restart_readable = lambda *args, **kwargs: 0
    verify.check_restart_header = lambda *args, **kwargs: 0
    config = gconfig.load(config_file)
    n = 0
    for name, scene, scene_name, starts_from in _runs(config):
        run_dir = out / name
        kwargs = {}
        if starts_from is not None:
            kwargs = {"restart_from": last_segment(out / starts_from)[0],
                      "delete_above": 0.05, "reduced": False}
        gsim.simulate(scene, run_dir, scene_name=scene_name, keep_dumps=True,
                      controller=gsim.FixedController(scene.timing.segment_time),
                      log=lambda _line: None, **kwargs)
        n += 1
    c = config["convergence"]
    material = Material(**config["material"])
    for dt in c["restitution_dt"]:
        for wall in (False, True):
            path = out / "restitution" / f"dt~{dt:g}_wall~{int(wall)}.in"
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(collision.render_input(material, dt, c["impact_speed"], wall=wall))
            n += 1
    return n


def compare(a: Path, b: Path) -> tuple[int, list[str]]:
    """(files compared, what differs) between the deck trees ``a`` and ``b``."""
    def decks(root):
        return {str(p.relative_to(root)) for p in root.rglob("*")
                if p.is_file() and DECK_FILES.search(p.name)}
    da, db = decks(a), decks(b)
    bad = [f"only in {a}: {f}" for f in sorted(da - db)]
    bad += [f"only in {b}: {f}" for f in sorted(db - da)]
    bad += [f"differs: {f}" for f in sorted(da & db)
            if not filecmp.cmp(a / f, b / f, shallow=False)]
    return len(da | db), bad


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tree", action="append", type=Path, required=True,
                    help="a source tree (twice: the two to compare)")
    ap.add_argument("--config", type=Path, help="config file (default: the first tree's)")
    ap.add_argument("--out", type=Path, default=Path("/tmp/granflow-decks"))
    ap.add_argument("--write", type=Path, help=argparse.SUPPRESS)  # one tree's writer
    args = ap.parse_args(argv)
    if args.write is not None:
        print(json.dumps({"runs": write(args.config, args.write)}))
        return 0
    if len(args.tree) != 2:
        ap.error("give --tree twice")
    config = args.config or args.tree[0] / "config" / "config.yaml"
    outs = []
    for i, tree in enumerate(args.tree):
        out = args.out / f"tree{i}"
        subprocess.run(["rm", "-rf", str(out)], check=True)
        env = {**os.environ, "PYTHONPATH": str(tree.resolve() / "src")}
        done = subprocess.run([sys.executable, __file__, "--tree", str(tree), "--config",
                               str(config.resolve()), "--write", str(out)],
                              env=env, check=True, capture_output=True, text=True)
        print(f"{tree}: {json.loads(done.stdout.splitlines()[-1])['runs']} runs -> {out}")
        outs.append(out)
    n, bad = compare(*outs)
    for line in bad:
        print(line)
    print(f"{n} deck files compared: {'all byte-identical' if not bad else f'{len(bad)} differ'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
