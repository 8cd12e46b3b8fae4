"""Snakemake adapter: reduce one scene's dumps into profiles.nc (granflow.run.runs)."""

import sys

from granflow.run.runs import reduce_run

log = open(snakemake.log[0], "a", buffering=1)
sys.stdout = sys.stderr = log

reduce_run(snakemake.input.manifest, snakemake.output[0],
           bin_width_over_d=snakemake.params.bin_width_over_d,
           config_subset=snakemake.params.config_subset)
