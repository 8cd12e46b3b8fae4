"""Issue 32's levers on the default run's wall time, each measured on one finished run.

Reads the results tree of ``snakemake`` from an empty ``results/`` and Snakemake's own log
of that run (its standard error: job start and finish times) and measures, per lever, what
it costs or saves in that run:

- **chain entry**: the bead-seconds of the h_stop chains' fresh piles (probes started from
  nothing, not from the probe before) against the chains' total;
- **scene stop**: the scenes' bead-seconds against what they would cost run to
  ``timing.max_time`` before averaging, and the averaging time run past ``average_time``;
- **settle**: the bead-seconds of every fresh settle (scenes and chains' fresh piles), and how
  many distinct (seed, bed, bead count) they are: the most one shared settled pack could save;
- **nothing extra in all**: each distinct scene point of the run's grid, and the figures it
  alone feeds (a point that feeds none is in ``all`` for nothing);
- **probe overhead**: the chains' job wall time against the probes' wall time and
  LIGGGHTS' own loop time (from each segment's log), per segment and per job;
- **cores busy**: the core-seconds the jobs held (threads x wall, from the log's start and
  finish times) against 2 x the run's wall, and how long before the end fewer than 2 cores
  were busy.

``benchmarks/default_run.py`` calls :func:`measure` and stores its numbers under ``levers``
in ``reference/speed/default-run.json``; run alone it prints them::

    PYTHONPATH=src .venv/bin/python benchmarks/default_run_levers.py results run/err.log
"""

from __future__ import annotations

import json
import re
import sys
from datetime import datetime
from pathlib import Path
from typing import Any

START = re.compile(r"^\[(\w{3} \w{3} +\d+ [\d:]+ \d{4})\]\n(?:local)?(?:rule|checkpoint|"
                   r"localcheckpoint) (\w+):\n(.*?)(?=\n\n|\n\[|\Z)", re.MULTILINE | re.DOTALL)
FINISH = re.compile(r"^\[(\w{3} \w{3} +\d+ [\d:]+ \d{4})\]\nFinished jobid: (\d+)", re.MULTILINE)
LOOP = re.compile(r"Loop time of ([\d.e+-]+) on (\d+) procs for (\d+) steps")


def _when(stamp: str) -> float:
    return datetime.strptime(" ".join(stamp.split()), "%a %b %d %H:%M:%S %Y").timestamp()


def last_steps(results: Path) -> dict[Path, dict[str, Any]]:
    """chain directory -> its last step record."""
    out = {}
    for d in {p.parent for p in (results / "hstop").rglob("step~*.json")}:
        last = max(d.glob("step~*.json"), key=lambda p: int(p.stem.split("~")[1]))
        out[d] = json.loads(last.read_text())
    return out


def chain_entry(records: list[dict[str, Any]]) -> dict[str, float]:
    """Bead-seconds of the chains' fresh piles against all their probes'."""
    probes = [p for record in records for p in record["probes"]]
    fresh = [p for p in probes if p.get("source") is None]
    total = sum(p["bead_seconds"] for p in probes)
    fresh_s = sum(p["bead_seconds"] for p in fresh)
    return {"chains": len(records), "probes": len(probes), "fresh_piles": len(fresh),
            "chain_bead_s": total, "fresh_pile_bead_s": fresh_s,
            "fresh_share": fresh_s / total if total else float("nan")}


def _settled_time(manifest: dict[str, Any]) -> float:
    first = manifest["segments"][0]
    return float(first["t_end"]) - int(first["steps"]) * float(manifest["dt"])


def scene_stop(results: Path) -> dict[str, float]:
    """The scenes' bead-seconds, what running each to max_time would cost, and the
    averaging time past average_time."""
    done = to_max = past = settle = 0.0
    n = unsteady = 0
    for path in (results / "scenes").rglob("run/manifest.json"):
        m = json.loads(path.read_text())
        beads, dt, timing = int(m["scene"]["n_particles"]), float(m["dt"]), m["scene"]["timing"]
        t_settled = _settled_time(m)
        averaged = sum(int(s["steps"]) for s in m["segments"] if s["phase"] == "average") * dt
        done += float(m["particle_steps"]) * dt
        to_max += beads * (t_settled + float(timing["max_time"]) + float(timing["average_time"]))
        past += beads * max(0.0, averaged - float(timing["average_time"]))
        settle += beads * t_settled
        n += 1
        unsteady += not m.get("steady", False)
    return {"scenes": n, "unsteady": unsteady, "scene_bead_s": done,
            "run_to_max_time_bead_s": to_max, "averaged_past_average_time_bead_s": past,
            "settle_bead_s": settle}


def settles(results: Path, records: list[dict[str, Any]]) -> dict[str, float]:
    """Every fresh settle of the run: scenes and the chains' fresh piles, by (seed, bed,
    beads)."""
    keys: list[tuple] = []
    bead_s = 0.0
    for path in (results / "scenes").rglob("run/manifest.json"):
        m = json.loads(path.read_text())
        s = m["scene"]
        keys.append((s["seed"], json.dumps(s["bed"], sort_keys=True), s["n_particles"]))
        bead_s += int(s["n_particles"]) * _settled_time(m)
    for record in records:
        for probe in record["probes"]:
            if probe.get("source") is not None:
                continue
            run = Path(probe["run"])
            m = json.loads((run / "manifest.json").read_text())
            s = m["scene"]
            keys.append((s["seed"], json.dumps(s["bed"], sort_keys=True), s["n_particles"]))
            bead_s += int(s["n_particles"]) * _settled_time(m)
    return {"fresh_settles": len(keys), "distinct_seed_bed_beads": len(set(keys)),
            "settle_bead_s": bead_s}


def all_contents(cfg: dict[str, Any]) -> dict[str, Any]:
    """The distinct scene points of the grid, and the figures each feeds on its own."""
    from granflow.model import sweep
    from granflow.present.figures import registry

    points = {r.point.name: r.point for r in sweep.scene_runs(cfg, cfg)}
    fed = {name: registry.figures_fed_by(*registry.grid_datasets([p])) for name, p in
           points.items()}
    return {"points": len(points), "feeding_no_figure": sorted(k for k, v in fed.items()
                                                                if not v),
            "figures_per_point": {k: v for k, v in sorted(fed.items())}}


def probe_overhead(results: Path, records: list[dict[str, Any]]) -> dict[str, float]:
    """The chains' job wall against their probes' wall and LIGGGHTS' loop time."""
    probe_wall = loop = 0.0
    segments = probes = 0
    for record in records:
        for probe in record["probes"]:
            probe_wall += probe["wall_seconds"]
            probes += 1
            run = Path(probe["run"])
            for log in run.glob("*.log"):
                for m in LOOP.finditer(log.read_text(errors="replace")):
                    loop += float(m[1])
                    segments += log.name.startswith("seg") and int(m[3]) > 0
    bench = results / "benchmarks" / "hstop_step"
    job_wall = sum(float(f.read_text().splitlines()[1].split("\t")[0])
                   for f in bench.rglob("*.tsv"))
    return {"jobs": probes, "segments": segments, "job_wall_s": job_wall,
            "probe_wall_s": probe_wall, "liggghts_loop_s": loop,
            "per_segment_overhead_s": (probe_wall - loop) / segments if segments else 0.0,
            "per_job_overhead_s": (job_wall - probe_wall) / probes if probes else 0.0}


def cores_busy(err_log: Path, cores: int = 2) -> dict[str, float]:
    """Core-seconds held by jobs against cores x wall, and the tail with a core idle."""
    text = err_log.read_text(errors="replace")
    starts: dict[str, tuple[float, int]] = {}
    for m in START.finditer(text):
        body = m[3]
        jobid = re.search(r"jobid: (\d+)", body)
        threads = re.search(r"threads: (\d+)", body)
        if jobid:
            starts[jobid[1]] = (_when(m[1]), int(threads[1]) if threads else 1)
    events: list[tuple[float, int]] = []
    for m in FINISH.finditer(text):
        if m[2] in starts:
            t0, k = starts[m[2]]
            events += [(t0, k), (_when(m[1]), -k)]
    if not events:
        return {}
    events.sort()
    t_first, t_last = events[0][0], events[-1][0]
    held = 0.0
    level, full_until = 0, t_first
    prev = t_first
    for t, dk in events:
        held += level * (t - prev)
        if level >= cores:
            full_until = t
        level, prev = level + dk, t
    wall = t_last - t_first
    return {"jobs_wall_s": wall, "core_s_held": held, "cores": cores,
            "utilisation": held / (cores * wall) if wall else float("nan"),
            "tail_with_a_core_idle_s": t_last - full_until}


def measure(results: Path, err_log: Path | None, cfg: dict[str, Any]) -> dict[str, Any]:
    """Every lever's numbers (``cores_busy`` only with Snakemake's log)."""
    records = list(last_steps(results).values())  # every chain's last step, read once
    out = {"chain_entry": chain_entry(records), "scene_stop": scene_stop(results),
           "settle": settles(results, records), "all_contents": all_contents(cfg),
           "probe_overhead": probe_overhead(results, records)}
    if err_log is not None and err_log.is_file():
        out["cores_busy"] = cores_busy(err_log)
    return out


if __name__ == "__main__":
    from granflow.model import config as gconfig

    print(json.dumps(measure(Path(sys.argv[1]), Path(sys.argv[2]) if len(sys.argv) > 2
                             else None, gconfig.load(Path(__file__).resolve().parents[1] /
                                                     "config" / "config.yaml")), indent=1))
