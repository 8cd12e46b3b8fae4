"""Snakemake adapter: the h_stop of a finished chain (granflow.run.hstop_chain.summary)."""

import json

from granflow.core import joblog
from granflow.core.atomic import atomic_write_text
from granflow.run.hstop_chain import summary as hstop_summary

log = joblog.start(snakemake.log[0])

case = snakemake.params.case
summary = hstop_summary(snakemake.input[0], theta=case["theta"], gamma=case["gamma"],
                        lambda_over_d=case["lambda_over_d"],
                        tolerance_over_d=snakemake.params.tolerance_over_d)
summary["seed"] = int(snakemake.params.seed)  # the chain's realization (provenance)
atomic_write_text(snakemake.output[0], json.dumps(summary, indent=1))
