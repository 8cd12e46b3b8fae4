"""Each headline law's value per seed, beside the mean ± standard error over the seeds:
the realization table of docs/ladder.md, from a finished run's ``fits.nc`` and ``fits.csv``.

The rows are those of the README headline (granflow.analysis.headline.headline_records);
a seed whose fit failed is printed as "failed".

    .venv/bin/python benchmarks/fits_per_seed.py results
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np
import xarray as xr

from granflow.analysis import laws
from granflow.analysis.headline import headline_records, row_verdict


def _fmt(x: float) -> str:
    return "failed" if not math.isfinite(x) else f"{x:.4g}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, help="a run's results/ directory")
    args = ap.parse_args()
    ds = xr.open_dataset(args.results / "fits" / "fits.nc")
    with open(args.results / "tables" / "fits.csv", newline="") as fh:
        records = headline_records(list(csv.DictReader(fh)))
    seeds = [int(s) for s in ds["seed"].values]
    print("| law | parameter | condition | " + " | ".join(f"seed {s}" for s in seeds)
          + " | mean ± s.e. (n) | paper | verdict |")
    print("|---|---|---|" + "---|" * len(seeds) + "---|---|---|")
    keys = [(str(lw), str(c)) for lw, c in zip(ds["law"].values, ds["condition"].values)]
    parameters = [str(p) for p in ds["parameter"].values]
    for r in records:
        if str(r["status"]).startswith("failed: " + laws.GRID_LIMITED):
            continue  # said once by the headline
        idx = [i for i, k in enumerate(keys) if k == (r["law"], r["condition"])]
        if not idx or r["parameter"] not in parameters:
            continue
        per_seed = ds["value_per_seed"].isel(fit=idx[0]).sel(parameter=r["parameter"]).values
        ok = per_seed[np.isfinite(per_seed)]
        mean = (f"{ok.mean():.4g} ± {ok.std(ddof=1) / math.sqrt(ok.size):.2g} ({ok.size})"
                if ok.size > 1 else (f"{ok[0]:.4g} (1)" if ok.size else "n/a"))
        ref = float(r["paper_value"] or "nan")
        # no paper value beside a failed fit
        paper = f"{ref:.4g}" if math.isfinite(ref) and r["status"] == "ok" else ""
        print(f"| {laws.law(r['law']).equation} | {r['parameter']} | {r['condition']} | "
              + " | ".join(_fmt(float(v)) for v in per_seed)
              + f" | {mean} | {paper} | {row_verdict(r)} |")


if __name__ == "__main__":
    main()
