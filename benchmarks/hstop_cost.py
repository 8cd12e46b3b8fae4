"""Cost of the h_stop search: probes, bead-seconds and core-seconds of two results trees.

For each h_stop case of the config (the default: the 18 cases of the quick preset), reads the
last step file of its chain in each tree (``<results>/hstop/<case>/step~K.json``) and prints

* probes: the probes the chain ran;
* bead-seconds: sum over its probes of N x simulated time (settling included);
* core-seconds: sum over its probes of the probe's wall time x its MPI ranks
  (``manifest.json``), i.e. the LIGGGHTS runs and their segment bookkeeping; and the sum of
  the chain's Snakemake benchmark files (``benchmarks/hstop_step/<case>/step~K.tsv``,
  wall x threads) when the tree has them;
* CPU seconds of the LIGGGHTS runs, when the step files record them (``cpu_seconds``);

then the totals, the ratios new / old, and each case's result in both trees (kind, h_stop/d
+- half width) with whether the new one lies within the old one's half width.

    .venv/bin/python benchmarks/hstop_cost.py --old /work/base/results --new results
        [--config config/config.yaml]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

from granflow.model import config as gconfig
from granflow.model import sweep
from granflow.run.hstop_search import from_json, result

ROOT = Path(__file__).resolve().parents[1]


def chain_cost(results: Path, case: str) -> dict | None:
    """Probes, bead-seconds, core-seconds, CPU seconds and result of one chain (None: absent)."""
    chain = results / "hstop" / case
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
    for k in range(len(steps)):
        tsv = results / "benchmarks" / "hstop_step" / case / f"step~{k}.tsv"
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", type=Path, required=True)
    ap.add_argument("--new", type=Path, required=True)
    ap.add_argument("--config", type=Path, default=ROOT / "config" / "config.yaml")
    args = ap.parse_args()
    config = gconfig.load(args.config)
    cases = [c.name for c in sweep.hstop_cases(config)]
    keys = ("probes", "bead_seconds", "core_seconds", "bench_seconds", "cpu_seconds")
    total = {t: dict.fromkeys(keys, 0.0) for t in ("old", "new")}
    both = {t: dict.fromkeys(keys, 0.0) for t in ("old", "new")}  # cases finished in both
    n_both = 0
    print(f"{'case':34s} {'probes':>9s} {'bead-s old/new':>17s} {'core-s old/new':>15s} "
          f"{'result old':>14s} {'result new':>14s}  agreement")
    for case in cases:
        old, new = chain_cost(args.old, case), chain_cost(args.new, case)
        for tag, c in (("old", old), ("new", new)):
            for k in keys:
                total[tag][k] += c[k] if c else math.nan
        if old and new and old["finished"] and new["finished"]:
            n_both += 1
            for tag, c in (("old", old), ("new", new)):
                for k in keys:
                    both[tag][k] += c[k]
        o = old or dict.fromkeys(keys, math.nan)
        n = new or dict.fromkeys(keys, math.nan)
        print(f"{case:34s} {o['probes']:4.0f}/{n['probes']:<4.0f} "
              f"{o['bead_seconds']:8.0f}/{n['bead_seconds']:<8.0f} "
              f"{o['core_seconds']:7.0f}/{n['core_seconds']:<7.0f} "
              f"{fmt_result(old):>14s} {fmt_result(new):>14s}  {agreement(old, new)}")
    for title, tot in ((f"all {len(cases)} cases", total),
                       (f"the {n_both} cases finished in both trees", both)):
        print(f"\n{title}:")
        _print_totals(tot)


def _print_totals(total: dict) -> None:
    keys = ("probes", "bead_seconds", "core_seconds", "bench_seconds", "cpu_seconds")
    for k, label in zip(keys, ("probes", "bead-seconds (sum N x simulated time)",
                               "core-seconds (probe wall x ranks)",
                               "core-seconds (benchmark files, wall x threads)",
                               "CPU seconds of the LIGGGHTS runs")):
        o, n = total["old"][k], total["new"][k]
        print(f"{label:48s} old {o:10.0f}  new {n:10.0f}  new/old {n / o if o else math.nan:.3f}")


if __name__ == "__main__":
    main()
