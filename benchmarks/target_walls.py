"""The cost banner's wall-time range beside the measured wall time, target by target.

Each shipped target is run from an empty ``results/`` (and ``logs/``, ``.snakemake/``) on
the machine's cores with nothing else running; the banner Snakemake prints once it has planned
the target's jobs (``granflow.present.banner``) is read back from the run's standard error,
and the run's wall time is the time the ``snakemake`` process took. Each record is merged
into the JSON file given (one record per target name), which ``granflow tables targets``
prints into docs/explanation/speed.md.

Measure one target (refuses to start unless ``results/``, ``logs/`` and ``.snakemake/`` are
empty or absent, and empties none of them itself)::

    PYTHONPATH=src .venv/bin/python benchmarks/target_walls.py measure \\
        --json reference/speed/targets.json smoke -- --config fidelity=smoke study=smoke

or record a run made otherwise, from its standard error and GNU ``time -v``'s report::

    PYTHONPATH=src .venv/bin/python benchmarks/target_walls.py record scenes \\
        --err scenes.err --time scenes.time --args scenes --commit abc1234 \\
        --json reference/speed/targets.json

A target too long to run here gets its banner alone, and the reason (``plan --json FILE --why TEXT NAME -- ARGS``). A run measured before the cost model changed keeps the banner it printed; ``rebanner NAME``
adds the banner this commit prints for the same plan (``snakemake -n`` with the run's
arguments from an empty ``results/``), so the table shows the current model against the
same measured wall time (the code that runs the jobs being unchanged between the two)::

    PYTHONPATH=src .venv/bin/python benchmarks/target_walls.py rebanner scenes \\
        --json reference/speed/targets.json
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from granflow.core.atomic import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
#: the Snakemake of this interpreter's environment
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
#: the banner's wall-time line: "| wall on 2 cores | | 53 s | 55 s | 1 min |"
WALL_LINE = re.compile(r"^\| wall on (\d+) cores \| \| ([^|]+) \| ([^|]+) \| ([^|]+) \|\s*$")
#: the banner's first line, which names the fidelity and the number of planned jobs
HEAD_LINE = re.compile(r"^granflow estimate of the jobs Snakemake plans: (\d+) jobs, "
                       r"fidelity (\S+), (\d+) cores")
UNITS = {"s": 1.0, "min": 60.0, "h": 3600.0}


def seconds_of(text: str) -> float:
    """A duration as the banner prints it ("53 s", "9 min", "1.1 h") in seconds."""
    value, unit = text.split()
    return float(value) * UNITS[unit]


def banner_of(stderr: str) -> dict[str, Any]:
    """The first banner in a run's standard error: planned jobs, fidelity, cores and the
    wall time under each bound, as printed and in seconds."""
    lines = stderr.splitlines()
    head = next((m for m in map(HEAD_LINE.match, lines) if m), None)
    wall = next((m for m in map(WALL_LINE.match, lines) if m), None)
    if head is None or wall is None:
        raise ValueError("no cost banner in the run's standard error")
    printed = [g.strip() for g in wall.groups()[1:]]
    return {"jobs": int(head.group(1)), "fidelity": head.group(2),
            "cores": int(wall.group(1)), "printed": dict(zip(("lower", "expected", "upper"),
                                                             printed)),
            **{f"{b}_s": seconds_of(p) for b, p in zip(("lower", "expected", "upper"),
                                                      printed)}}


#: the run's progress line (granflow.present.progress)
PROGRESS = re.compile(r"granflow progress: (\d+) % of the priced work done .*?, "
                      r"(?:(\d+)h)?(\d+)m(\d+)s elapsed, about (?:(\d+)h)?(?:(\d+)m)?(\d+)s left")


def _hms(h: str | None, m: str | None, s: str) -> float:
    return 3600.0 * int(h or 0) + 60.0 * int(m or 0) + int(s)


def clock_of(stderr: str, wall_s: float) -> dict[str, Any]:
    """The progress lines' time left against the time the run really had left (its wall
    time less the line's elapsed time; the seconds before the clock starts, Snakemake's
    start and plan, are left out): the worst ratio either way once 10 % of the priced work
    was done, and how many lines that covers."""
    worst, lines = 1.0, 0
    for m in PROGRESS.finditer(stderr):
        done = int(m[1])
        elapsed = _hms(m[2], m[3], m[4])
        left, real = _hms(m[5], m[6], m[7]), wall_s - elapsed
        if done < 10 or real <= 0 or left <= 0:
            continue
        lines += 1
        worst = max(worst, left / real, real / left)
    return {"lines_after_10pct": lines, "worst_ratio_after_10pct": worst if lines else None}


def elapsed_of(time_report: str) -> float:
    """Wall seconds from GNU ``time -v``'s "Elapsed (wall clock) time" line."""
    m = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", time_report)
    if m is None:
        raise ValueError("no 'Elapsed (wall clock) time' line in the time report")
    parts = [float(p) for p in m.group(1).split(":")]
    return sum(p * 60 ** k for k, p in enumerate(reversed(parts)))


def record(stderr: str, wall_s: float, args: list[str], exit_status: int,
           commit: str, machine: str) -> dict[str, Any]:
    banner = banner_of(stderr)
    inside = banner["lower_s"] <= wall_s <= banner["upper_s"]
    return {"command": " ".join(["snakemake", *args]), "banner": banner, "wall_s": wall_s,
            "clock": clock_of(stderr, wall_s),
            "exit_status": exit_status, "inside_range": inside,
            "expected_over_measured": banner["expected_s"] / wall_s,
            "commit": commit, "machine": machine}


def merge(path: Path, name: str, rec: dict[str, Any]) -> None:
    data = json.loads(path.read_text()) if path.is_file() else {}
    data[name] = rec
    atomic_write_text(path, json.dumps(data, indent=1, sort_keys=True) + "\n")


def commit_of(root: Path) -> str:
    return subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True, check=True).stdout.strip()


def require_empty(*dirs: str) -> None:
    """Exit unless each of ``dirs`` (under the project) is empty or absent: a target is
    measured, and its plan priced, from an empty ``results/``."""
    for d in dirs:
        p = ROOT / d
        if p.is_dir() and any(p.iterdir()):
            sys.exit(f"{p} is not empty: the target runs from an empty {', '.join(dirs)}; "
                     "move them aside first")


def measure(name: str, args: list[str], json_path: Path, machine: str) -> None:
    require_empty("results", "logs", ".snakemake")
    t0 = time.monotonic()
    run = subprocess.run([SNAKEMAKE, *args], check=False, cwd=ROOT, capture_output=True,
                         text=True)
    wall = time.monotonic() - t0
    (ROOT / "logs").mkdir(exist_ok=True)
    (ROOT / "logs" / f"target-walls-{name}.err").write_text(run.stderr)
    rec = record(run.stderr, wall, args, run.returncode, commit_of(ROOT), machine)
    merge(json_path, name, rec)
    print(json.dumps(rec, indent=1))


def dry_banner(args: list[str]) -> dict[str, Any]:
    """The banner ``snakemake -n`` prints at this commit for the same targets, from an empty
    ``results/`` (the same plan as the measured run's): the current cost model on the jobs
    that run ran."""
    require_empty("results", "logs")
    run = subprocess.run([SNAKEMAKE, "-n", *args], check=True, cwd=ROOT,
                         capture_output=True, text=True)
    return banner_of(run.stderr)


def rebanner(rec: dict[str, Any], banner: dict[str, Any], commit: str) -> dict[str, Any]:
    """``rec`` with the current model's banner for its plan beside the one its run printed."""
    wall = rec["wall_s"]
    return {**rec, "banner_now": {**banner, "commit": commit,
                                  "inside_range": banner["lower_s"] <= wall <= banner["upper_s"],
                                  "expected_over_measured": banner["expected_s"] / wall}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    m = sub.add_parser("measure", help="run a target from an empty results/ and record it")
    r = sub.add_parser("record", help="record a run made otherwise")
    pl = sub.add_parser("plan", help="record only the banner of a target not run here")
    pl.add_argument("name")
    pl.add_argument("--json", type=Path, required=True)
    pl.add_argument("--why", required=True, help="why it was not run (said in the table)")
    pl.add_argument("args", nargs=argparse.REMAINDER, help="snakemake's arguments, after --")
    n = sub.add_parser("rebanner", help="add this commit's banner for a recorded run's plan")
    n.add_argument("name")
    n.add_argument("--json", type=Path, required=True)
    for p in (m, r):
        p.add_argument("name", help="the target's name in the table (all, smoke, ...)")
        p.add_argument("--json", type=Path, required=True)
        p.add_argument("--machine", default="2 idle cores")
    m.add_argument("args", nargs=argparse.REMAINDER, help="snakemake's arguments, after --")
    r.add_argument("--err", type=Path, required=True, help="the run's standard error")
    r.add_argument("--time", type=Path, required=True, help="GNU time -v's report")
    r.add_argument("--args", default="", help="snakemake's arguments, as one string")
    r.add_argument("--commit", required=True)
    r.add_argument("--exit-status", type=int, default=0)
    a = ap.parse_args()
    if a.what == "plan":
        args = [x for x in a.args if x != "--"]
        rec = {"command": " ".join(["snakemake", *args]), "banner": dry_banner(args),
               "wall_s": None, "not_run": a.why, "commit": commit_of(ROOT)}
        merge(a.json, a.name, rec)
        print(json.dumps(rec, indent=1))
        return
    if a.what == "rebanner":
        rec = json.loads(a.json.read_text())[a.name]
        args = [x for x in rec["command"].split()[1:]]
        rec = rebanner(rec, dry_banner(args), commit_of(ROOT))
        merge(a.json, a.name, rec)
        print(json.dumps(rec["banner_now"], indent=1))
        return
    if a.what == "measure":
        measure(a.name, [x for x in a.args if x != "--"], a.json, a.machine)
        return
    rec = record(a.err.read_text(), elapsed_of(a.time.read_text()), a.args.split(),
                 a.exit_status, a.commit, a.machine)
    merge(a.json, a.name, rec)
    print(json.dumps(rec, indent=1))


if __name__ == "__main__":
    main()
