"""Snakemake adapter: one step of the h_stop search (granflow.run.hstop.hstop_step)."""


from granflow.core import joblog
from granflow.run.hstop import hstop_step

# die_with_job: a job whose Snakemake is killed stops writing its run directory
log = joblog.start(snakemake.log[0], die_with_job=True)

hs = snakemake.params.probe
n_min, n_max = snakemake.params.range
hstop_step(snakemake.input.previous or None, snakemake.output[0],
           scene_params=snakemake.params.scene, n_min=n_min, n_max=n_max,
           probe_root=snakemake.params.probe_root, threshold=hs["threshold"],
           window=hs["window"], probe_time=hs["probe_time"],
           tolerance_over_d=hs["tolerance_over_d"], mpi_ranks=snakemake.threads,
           neighbours=snakemake.params.neighbours,
           log=log)
