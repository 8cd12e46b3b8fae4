"""Snakemake adapter: one step of an h_stop chain (granflow.run.hstop_chain.chain_of)."""

from pathlib import Path

from granflow.core import joblog
from granflow.run import hstop_chain

# die_with_job: a job whose Snakemake is killed stops writing its run directory
log = joblog.start(snakemake.log[0], die_with_job=True)

n_min, n_max = snakemake.params.range
chain = hstop_chain.chain_of(snakemake.params.protocol, snakemake.params.probe_root,
                             scene_params=snakemake.params.scene, n_min=n_min, n_max=n_max,
                             settings=snakemake.params.settings, mpi_ranks=snakemake.threads,
                             neighbours=snakemake.params.neighbours)
previous = snakemake.input.previous
chain.step(Path(previous) if previous else None, Path(snakemake.output[0]), log)
