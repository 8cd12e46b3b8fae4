"""Adapter: the convergence jobs' rows -> convergence.csv, convergence.nc, error_vs_cost.png."""

import sys

from granflow import __version__
from granflow.studies import convergence

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821
rows = convergence.load_rows(list(snakemake.input))  # noqa: F821
csv, nc, png = snakemake.output  # noqa: F821
df = convergence.write_outputs(rows, csv, nc, png, attrs={
    "granflow_version": __version__, "convergence": snakemake.params.convergence})  # noqa: F821
print(df.to_string(), file=sys.stderr)
