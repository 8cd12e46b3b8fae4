"""Each headline law's value per seed, beside its headline row (mean ± standard error over
the seeds, paper, band, verdict), from a finished
run's ``fits.nc`` (the per-seed values) and ``fits.csv`` (the rows of the README headline,
granflow.analysis.headline.row_cells). A seed whose fit failed is printed as "failed".

    .venv/bin/python benchmarks/fits_per_seed.py results
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import xarray as xr

from granflow.analysis.headline import HEADER, headline_records, is_grid_limited, row_cells

#: the per-seed columns go after law, parameter and condition
N_KEY_COLUMNS = 3


def _fmt(x: float) -> str:
    return "failed" if not math.isfinite(x) else f"{x:.4g}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, help="a run's results/ directory")
    args = ap.parse_args()
    ds = xr.open_dataset(args.results / "fits" / "fits.nc")
    with open(args.results / "tables" / "fits.csv", newline="") as fh:
        records = headline_records(list(csv.DictReader(fh)))
    seed_columns = [f"seed {int(s)}" for s in ds["seed"].values]
    header = [*HEADER[:N_KEY_COLUMNS], *seed_columns, *HEADER[N_KEY_COLUMNS:]]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    keys = [(str(lw), str(c)) for lw, c in zip(ds["law"].values, ds["condition"].values)]
    parameters = [str(p) for p in ds["parameter"].values]
    for r in records:
        if is_grid_limited(r):
            continue  # said once by the headline
        if (r["law"], r["condition"]) not in keys or r["parameter"] not in parameters:
            continue
        per_seed = (ds["value_per_seed"].isel(fit=keys.index((r["law"], r["condition"])))
                    .sel(parameter=r["parameter"]).values)
        cells = row_cells(r)
        cells[N_KEY_COLUMNS:N_KEY_COLUMNS] = [_fmt(float(v)) for v in per_seed]
        print("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")


if __name__ == "__main__":
    main()
