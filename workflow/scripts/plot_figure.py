"""Snakemake adapter: one of the paper's figures (granflow.present.figures.registry) as PNG
and PDF."""

from pathlib import Path

from granflow.analysis import fit_store
from granflow.analysis import sweep_fits as analysis
from granflow.core import joblog
from granflow.present.figures import registry
from granflow.reduce import collect

log = joblog.start(snakemake.log[0])

name = snakemake.wildcards.fig
sweep = collect.open_sweep(snakemake.input.sweep)
fits = fit_store.load_fits(snakemake.input.fits)
hstop = analysis.open_hstop(snakemake.input)
outdir = Path(snakemake.output.png).parent
paths = registry.make_all(sweep, hstop, fits, outdir, names=[name])
print("wrote", ", ".join(map(str, paths)))
