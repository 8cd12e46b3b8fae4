"""Snakemake adapter: one of the paper's figures (granflow.figures) as PNG and PDF."""

import sys
from pathlib import Path

from granflow import analysis, collect, figures

log = open(snakemake.log[0], "w", buffering=1)
sys.stdout = sys.stderr = log

name = snakemake.wildcards.fig
sweep = collect.open_sweep(snakemake.input.sweep)
pairs = analysis.load_fits(snakemake.input.fits)
hstop = analysis.open_hstop(snakemake.input)
outdir = Path(snakemake.output.png).parent
paths = figures.make_all(sweep, hstop, pairs, outdir, names=[name])
print("wrote", ", ".join(map(str, paths)))
