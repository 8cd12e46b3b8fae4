"""Snakemake adapter: one chain of the phase diagram (granflow.run.phase.GammaChain, run by
granflow.run.chain_run.run_chain)."""

import json

from granflow.core import joblog
from granflow.core.atomic import atomic_write_text
from granflow.model import phase as gphase
from granflow.run import chain_run, phase

# die_with_job: a job whose Snakemake is killed stops writing its run directory
log = joblog.start(snakemake.log[0], die_with_job=True)

ranks = snakemake.threads
gamma_chain = phase.GammaChain.of(snakemake.params.out_dir, snakemake.params.config_subset,
                                  gphase.PhaseChain(**snakemake.params.chain), mpi_ranks=ranks)
last = chain_run.run_chain(gamma_chain, log=log)
out = phase.summary(last, chain=snakemake.params.chain, mpi_ranks=ranks)
log(f"{gamma_chain.chain.name}: {out['kind']} Gamma_a = {out['gamma_a']:.4g} in "
    f"[{out['gamma_lo']:.4g}, {out['gamma_hi']:.4g}] after {out['n_probes']} probes, "
    f"{out['wall_seconds']:.0f} s wall")
atomic_write_text(snakemake.output[0], json.dumps(out, indent=1))
