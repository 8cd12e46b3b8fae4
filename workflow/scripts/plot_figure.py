"""Snakemake adapter: one of the paper's figures (granflow.present.figures) as PNG and PDF."""

import sys
from pathlib import Path

from granflow.analysis import sweep_fits as analysis
from granflow.present import figures
from granflow.reduce import collect

log = open(snakemake.log[0], "w", buffering=1)
sys.stdout = sys.stderr = log

name = snakemake.wildcards.fig
sweep = collect.open_sweep(snakemake.input.sweep)
pairs = analysis.load_fits(snakemake.input.fits)
hstop = analysis.open_hstop(snakemake.input)
outdir = Path(snakemake.output.png).parent
paths = figures.make_all(sweep, hstop, pairs, outdir, names=[name])
print("wrote", ", ".join(map(str, paths)))
