"""Snakemake adapter: every scene's profiles.nc -> results/sweep/sweep.nc (granflow.reduce.collect).

A profiles.nc that does not open as netCDF (damaged after its job) is removed, so that the
next `snakemake` reduces its scene again, and the job ends with one line naming the file.
"""

import sys
from pathlib import Path

import xarray as xr

from granflow.core import joblog
from granflow.reduce import collect

log = joblog.start(snakemake.log[0])

for path in map(Path, snakemake.input.profiles):
    try:
        with xr.open_dataset(path) as ds:
            ds.load()
    except Exception as err:  # noqa: BLE001 - any failure to read it: not a netCDF file
        path.unlink(missing_ok=True)
        why = " ".join(str(err).split())[:200] or type(err).__name__
        message = (f"collect_sweep: {path}: not a readable netCDF file ({why}); removed, so "
                   "the next `snakemake` reduces its scene again")
        for stream in (sys.stderr, sys.__stderr__):  # the job's log and Snakemake's output
            print(message, file=stream, flush=True)
        sys.exit(1)

sweep = collect.collect_files(list(snakemake.input.profiles), points=snakemake.params.points)
collect.write_sweep(sweep, snakemake.output[0])
print(f"collected {sweep.sizes['scene']} scene(s), {sweep.attrs['n_steady']} steady, "
      f"into {snakemake.output[0]}")
