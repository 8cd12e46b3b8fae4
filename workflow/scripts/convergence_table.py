"""Adapter: the convergence jobs' rows -> convergence.csv, convergence.nc, error_vs_cost.png."""

from granflow import __version__
from granflow.core import joblog
from granflow.studies import convergence

log = joblog.start(snakemake.log[0])  # noqa: F821
rows = convergence.load_rows(list(snakemake.input))  # noqa: F821
csv, nc, png = snakemake.output  # noqa: F821
df = convergence.write_outputs(rows, csv, nc, png, attrs={
    "granflow_version": __version__, "convergence": snakemake.params.convergence})  # noqa: F821
log(df.to_string())
