"""Snakemake adapter: every scene's profiles.nc -> results/sweep/sweep.nc (granflow.reduce.collect)."""

import sys

from granflow.reduce import collect

log = open(snakemake.log[0], "w", buffering=1)
sys.stdout = sys.stderr = log

sweep = collect.collect_files(list(snakemake.input.profiles), points=snakemake.params.points)
collect.write_sweep(sweep, snakemake.output[0])
print(f"collected {sweep.sizes['scene']} scene(s), {sweep.attrs['n_steady']} steady, "
      f"into {snakemake.output[0]}")
