"""Snakemake adapter: every phase chain into results/phase/phase.nc (granflow.run.phase)."""

import json
from pathlib import Path

from granflow import __version__
from granflow.core import joblog
from granflow.core.provenance import write_dataset
from granflow.engine import liggghts_run
from granflow.run.phase import collect

log = joblog.start(snakemake.log[0])

cfg = snakemake.params.config_subset
summaries = [json.loads(Path(p).read_text()) for p in snakemake.input]
ds = collect(summaries, theta_c=cfg["phase"]["theta_c"])
ds.attrs.update(granflow_version=__version__, liggghts_version=liggghts_run.version(),
                config=json.dumps(cfg, sort_keys=True))
write_dataset(ds, snakemake.output[0])
