"""Snakemake adapter: one chain of the phase diagram's Gamma search (granflow.run.phase)."""

import json

from granflow.core import joblog
from granflow.core.atomic import atomic_write_text
from granflow.model import phase as gphase
from granflow.run import phase

# die_with_job: a job whose Snakemake is killed stops writing its run directory
log = joblog.start(snakemake.log[0], die_with_job=True)

cfg = snakemake.params.config_subset
chain = gphase.PhaseChain(**snakemake.params.chain)
ranks = snakemake.threads


def make_scene(gamma, fresh):
    return gphase.scene(cfg, chain, gamma, fresh, mpi_ranks=ranks)


last = phase.run_chain(snakemake.params.out_dir, make_scene=make_scene,
                       protocol=chain.protocol, settings=cfg["phase"], probe=cfg["hstop"],
                       log=log)
out = phase.summary(last, chain=snakemake.params.chain, tolerance=cfg["phase"]["tolerance"],
                    mpi_ranks=ranks)
log(f"{chain.name}: {out['kind']} Gamma_a = {out['gamma_a']:.4g} in "
    f"[{out['gamma_lo']:.4g}, {out['gamma_hi']:.4g}] after {out['n_probes']} probes, "
    f"{out['wall_seconds']:.0f} s wall")
atomic_write_text(snakemake.output[0], json.dumps(out, indent=1))
