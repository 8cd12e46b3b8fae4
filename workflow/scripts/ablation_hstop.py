"""Snakemake adapter: one whole h_stop chain of an ablation variant -> hstop.json
(granflow.studies.ablation.run_hstop_chain)."""

import json
import sys
from pathlib import Path

from granflow.run.simulate import atomic_write_text, die_with, job_pid
from granflow.studies.ablation import run_hstop_chain

die_with(job_pid())

log = open(snakemake.log[0], "a", buffering=1)
sys.stdout = sys.stderr = log

out = Path(snakemake.output[0])
summary = run_hstop_chain(snakemake.params.chain, snakemake.params.case, snakemake.params.hstop,
                          out.parent, mpi_ranks=snakemake.threads,
                          log=lambda line: print(line, flush=True))
atomic_write_text(out, json.dumps(summary, indent=1))
