"""Snakemake adapter: one step of an h_stop chain (granflow.run.hstop_chain.step)."""


from granflow.core import joblog
from granflow.run import hstop_chain

# die_with_job: a job whose Snakemake is killed stops writing its run directory
log = joblog.start(snakemake.log[0], die_with_job=True)

n_min, n_max = snakemake.params.range
hstop_chain.step(snakemake.input.previous or None, snakemake.output[0],
                 protocol=snakemake.params.protocol, scene_params=snakemake.params.scene,
                 n_min=n_min, n_max=n_max, root=snakemake.params.probe_root,
                 settings=snakemake.params.settings, mpi_ranks=snakemake.threads,
                 neighbours=snakemake.params.neighbours, log=log)
