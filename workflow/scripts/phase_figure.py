"""Snakemake adapter: Fig. 1 measured from results/phase/phase.nc
(granflow.present.figures.phase)."""

from pathlib import Path

import xarray as xr

from granflow.core import joblog
from granflow.present.figures.phase import fig01

log = joblog.start(snakemake.log[0])

with xr.open_dataset(snakemake.input.phase) as phase:
    phase.load()
hstop = None
found = snakemake.input.hstop
found = [found] if isinstance(found, str) else list(found)
if found:
    with xr.open_dataset(found[0]) as hs:
        hstop = hs.load()
paths = fig01(phase, hstop, Path(snakemake.output.png).parent)
log("wrote " + ", ".join(map(str, paths)))
