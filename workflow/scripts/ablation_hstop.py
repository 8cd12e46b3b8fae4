"""Snakemake adapter: one whole h_stop chain of an ablation variant -> hstop.json
(granflow.studies.ablation.run_hstop_chain)."""

import json
from pathlib import Path

from granflow.core import joblog
from granflow.core.atomic import atomic_write_text
from granflow.studies.ablation import run_hstop_chain

log = joblog.start(snakemake.log[0], die_with_job=True)

out = Path(snakemake.output[0])
summary = run_hstop_chain(snakemake.params.chain, snakemake.params.case, snakemake.params.hstop,
                          out.parent, mpi_ranks=snakemake.threads,
                          log=log)
atomic_write_text(out, json.dumps(summary, indent=1))
