"""Snakemake adapter: every scene's profiles.nc -> results/sweep/sweep.nc (granflow.reduce.collect)."""


from granflow.core import joblog
from granflow.reduce import collect

log = joblog.start(snakemake.log[0])

sweep = collect.collect_files(list(snakemake.input.profiles), points=snakemake.params.points)
collect.write_sweep(sweep, snakemake.output[0])
print(f"collected {sweep.sizes['scene']} scene(s), {sweep.attrs['n_steady']} steady, "
      f"into {snakemake.output[0]}")
