"""Snakemake adapter: the report's HTML tables (granflow.present.report)."""

import glob
import sys
from pathlib import Path

from granflow.present import report

log = open(snakemake.log[0], "a", buffering=1)
sys.stdout = sys.stderr = log

Path(snakemake.output.fits).write_text(report.fits_page(snakemake.input.fits))
Path(snakemake.output.runs).write_text(report.provenance_page(snakemake.input.profiles))
benchmarks = sorted(glob.glob("benchmarks/**/*.tsv", recursive=True))
Path(snakemake.output.cost).write_text(report.cost_page(benchmarks, snakemake.params.convergence))
figures = [f for f in snakemake.input.figures if str(f).endswith(".png")]
Path(snakemake.output.page).write_text(report.one_page(
    figures, snakemake.input.fits, "granflow: Figs. 2-13 and the fitted laws beside the paper"))
