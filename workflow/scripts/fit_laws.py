"""Snakemake adapter: sweep.nc (+ hstop.nc) -> fits.csv and fits.nc (granflow.analysis.sweep_fits)."""

import json

from granflow.analysis import fit_store
from granflow.analysis import sweep_fits as analysis
from granflow.core import joblog
from granflow.reduce import collect

log = joblog.start(snakemake.log[0])

sweep = collect.open_sweep(snakemake.input.sweep)
hstop = analysis.open_hstop(snakemake.input)
hstop_files = [str(f) for f in snakemake.input if str(f).endswith("hstop.nc")]
if hstop is None:
    print(f"no h_stop chain in this grid ({snakemake.params.hstop_file} is not made): Eq. 1, "
          "Eq. 2, Eqs. 5-6 and Gamma_c are not applicable to it")
fits = analysis.analysis_dataset(
    sweep, hstop, include_unsteady=bool(snakemake.params.include_unsteady),
    hstop_file=str(snakemake.params.hstop_file),
    attrs={"sweep": str(snakemake.input.sweep), "hstop": hstop_files[0] if hstop_files else "",
           "include_unsteady": int(bool(snakemake.params.include_unsteady)),
           "scene_provenance": sweep.attrs.get("scene_provenance", "{}"),
           "hstop_provenance": json.dumps(dict(hstop.attrs) if hstop is not None else {},
                                          default=str)})
fit_store.write_fits(fits, snakemake.output.csv, snakemake.output.nc)
print(f"{fits.sizes['seed']} realization(s), seeds {fits['seed'].values.tolist()}")
for name, cond, status in zip(fits["fit_name"].values, fits["condition"].values,
                              fits["status"].values):
    print(f"{name} [{cond}]: {status}")
