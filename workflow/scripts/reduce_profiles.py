"""Snakemake adapter: reduce one scene's dumps into profiles.nc (granflow.run.reduction)."""


from granflow.core import joblog
from granflow.run.reduction import reduce_run

log = joblog.start(snakemake.log[0])

reduce_run(snakemake.input.manifest, snakemake.output[0],
           bin_width_over_d=snakemake.params.bin_width_over_d,
           config_subset=snakemake.params.config_subset)
