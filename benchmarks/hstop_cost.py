"""Cost of the h_stop search: probes, bead-seconds and core-seconds of two results trees.

Each tree is read under its own config: the project's config/config.yaml merged with that
tree's ``--old-set`` / ``--new-set KEY=VALUE`` (as ``granflow estimate --config-override``
reads them), so its h_stop runs (case x seed, with the ``p~`` tag of inputs unlike the
shipped config's) are named as the workflow named them. A run's step files are
``<results>/hstop/<run>/step~K.json``; a tree from before the seed axis
(``<results>/hstop/<case>/step~K.json``) is read as seed 1. For each run it prints

* probes: the probes the chain ran;
* bead-seconds: sum over its probes of N x simulated time (settling included);
* core-seconds: sum over its probes of the probe's wall time x its MPI ranks
  (``manifest.json``), i.e. the LIGGGHTS runs and their segment bookkeeping; and the sum of
  the chain's Snakemake benchmark files (``benchmarks/hstop_step/<run>/step~K.tsv``,
  wall x threads) when the tree has them;
* CPU seconds of the LIGGGHTS runs, when the step files record them (``cpu_seconds``);

then the totals and the ratios new / old over the runs finished in both trees, and each
run's result in both trees (kind, h_stop/d +- half width) with whether the new one lies
within the old one's half width. Where a case has values from two seeds or more in both
trees, it prints their means +- standard errors over the seeds and whether the means differ
by more than twice the combined standard error (the realization spread).

    .venv/bin/python benchmarks/hstop_cost.py --old /work/base/results --new results \
        [--old-set seeds=[1,2,3]] [--new-set hstop.neighbours=true --new-set seeds=[1,2,3]]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

from granflow import cli as granflow_cli
from granflow.model import config as gconfig
from granflow.model import sweep
from granflow.run.hstop_search import from_json, result
from granflow.studies.ladder import combine

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("probes", "bead_seconds", "core_seconds", "bench_seconds", "cpu_seconds")


def chain_dir(results: Path, run: sweep.HStopRun) -> Path:
    """The run's step directory; a tree from before the seed axis holds seed 1 at the case."""
    chain = results / "hstop" / run.name
    old_layout = results / "hstop" / run.case.name
    if (not any(chain.glob("step~*.json")) and run.seed == 1 and not run.tag
            and any(old_layout.glob("step~*.json"))):
        return old_layout
    return chain


def chain_cost(results: Path, run: sweep.HStopRun) -> dict | None:
    """Probes, bead-seconds, core-seconds, CPU seconds and result of one chain (None: absent)."""
    chain = chain_dir(results, run)
    steps = sorted(chain.glob("step~*.json"), key=lambda p: int(p.stem.split("~")[1]))
    if not steps:
        return None
    record = json.loads(steps[-1].read_text())
    probes = record["probes"]
    core = 0.0
    for p in probes:
        manifest = chain / f"probe~{p['n']}" / "manifest.json"
        ranks = json.loads(manifest.read_text()).get("mpi_ranks", 1) if manifest.exists() else 1
        core += p["wall_seconds"] * ranks
    bench = 0.0
    rel = chain.relative_to(results / "hstop")
    for k in range(len(steps)):
        tsv = results / "benchmarks" / "hstop_step" / rel / f"step~{k}.tsv"
        if tsv.exists():
            with open(tsv) as fh:
                rows = list(csv.DictReader(fh, delimiter="\t"))
            bench += float(rows[-1]["s"]) if rows else math.nan
        else:
            bench = math.nan
    cpu = [p.get("cpu_seconds") for p in probes]
    res = result(from_json(json.dumps(record["bracket"])))
    return {"probes": len(probes), "finished": record["status"] != "probing",
            "bead_seconds": sum(p["n"] * p["simulated_time"] for p in probes),
            "core_seconds": core, "bench_seconds": bench,
            "cpu_seconds": sum(cpu) if all(c is not None for c in cpu) else math.nan,
            "kind": res.kind, "h": res.h_stop, "hw": res.half_width}


def fmt_result(c: dict | None) -> str:
    if c is None:
        return "absent"
    if c["kind"] == "value":
        return f"{c['h']:.2f} ± {c['hw']:.2f}"
    if c["kind"] == "upper_bound":
        return f"< {c['h']:.2f}"
    if c["kind"] == "lower_bound":
        return f">= {c['h']:.2f}"
    return c["kind"]


def agreement(old: dict | None, new: dict | None) -> str:
    """Whether the new result is the old one's kind and lies within the old half width."""
    if old is None or new is None or not new["finished"]:
        return "n/a"
    if old["kind"] != new["kind"]:
        return "other kind"
    if old["kind"] != "value":
        return "same kind"
    diff = abs(new["h"] - old["h"])
    return f"{'within' if diff <= old['hw'] + 1e-9 else 'OUTSIDE'} (|Δ| {diff:.2f})"


def realization_line(case: str, old: list[dict], new: list[dict]) -> str | None:
    """The case's means over seeds in both trees, and whether they differ by more than twice
    the combined standard error; None without two values in each tree."""
    vo = [c["h"] for c in old if c["kind"] == "value"]
    vn = [c["h"] for c in new if c["kind"] == "value"]
    if len(vo) < 2 or len(vn) < 2:
        return None
    (mo, _, so, _), (mn, _, sn, _) = combine(vo), combine(vn)
    se = math.hypot(so, sn)
    verdict = "within 2 s.e." if abs(mn - mo) <= 2 * se else "DIFFERS"
    return (f"{case:28s} old {mo:5.2f} ± {so:4.2f} ({len(vo)})  new {mn:5.2f} ± {sn:4.2f} "
            f"({len(vn)})  Δ {mn - mo:+5.2f}, 2 s.e. {2 * se:4.2f}: {verdict}")


def tree_config(sets: list[str]) -> dict:
    return gconfig.load(ROOT / "config" / "config.yaml",
                        overrides=granflow_cli.parse_overrides(sets))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", type=Path, required=True)
    ap.add_argument("--new", type=Path, required=True)
    ap.add_argument("--old-set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--new-set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()
    shipped = gconfig.load(ROOT / "config" / "config.yaml")
    runs = {}
    for tag, sets in (("old", args.old_set), ("new", args.new_set)):
        cfg = tree_config(sets)
        runs[tag] = {(r.case.name, r.seed): r for r in sweep.hstop_runs(cfg, reference=shipped)}
    keys = [k for k in runs["old"] if k in runs["new"]]
    total = {t: dict.fromkeys(KEYS, 0.0) for t in ("old", "new")}
    n_both = 0
    per_case: dict[str, dict[str, list[dict]]] = {}
    print(f"{'case':28s} seed {'probes':>9s} {'bead-s old/new':>17s} {'core-s old/new':>15s} "
          f"{'result old':>14s} {'result new':>14s}  agreement")
    for key in keys:
        old = chain_cost(args.old, runs["old"][key])
        new = chain_cost(args.new, runs["new"][key])
        if old and new and old["finished"] and new["finished"]:
            n_both += 1
            for tag, c in (("old", old), ("new", new)):
                for k in KEYS:
                    total[tag][k] += c[k]
                per_case.setdefault(key[0], {"old": [], "new": []})[tag].append(c)
        o = old or dict.fromkeys(KEYS, math.nan)
        n = new or dict.fromkeys(KEYS, math.nan)
        print(f"{key[0]:28s} {key[1]:4d} {o['probes']:4.0f}/{n['probes']:<4.0f} "
              f"{o['bead_seconds']:8.0f}/{n['bead_seconds']:<8.0f} "
              f"{o['core_seconds']:7.0f}/{n['core_seconds']:<7.0f} "
              f"{fmt_result(old):>14s} {fmt_result(new):>14s}  {agreement(old, new)}")
    print(f"\nthe {n_both} of {len(keys)} runs finished in both trees:")
    for k, label in zip(KEYS, ("probes", "bead-seconds (sum N x simulated time)",
                               "core-seconds (probe wall x ranks)",
                               "core-seconds (benchmark files, wall x threads)",
                               "CPU seconds of the LIGGGHTS runs")):
        o, n = total["old"][k], total["new"][k]
        print(f"{label:48s} old {o:10.0f}  new {n:10.0f}  new/old {n / o if o else math.nan:.3f}")
    lines = [line for case, c in per_case.items()
             if (line := realization_line(case, c["old"], c["new"]))]
    if lines:
        print("\nover the seeds (values only; mean ± standard error, realizations):")
        print("\n".join(lines))


if __name__ == "__main__":
    main()
