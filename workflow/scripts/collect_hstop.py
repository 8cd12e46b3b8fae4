"""Snakemake adapter: every h_stop summary into results/hstop/hstop.nc (granflow.run.hstop)."""

import json
from pathlib import Path

from granflow import __version__
from granflow.core import joblog
from granflow.core.provenance import write_dataset
from granflow.engine import liggghts_run
from granflow.run.hstop import collect_hstop

log = joblog.start(snakemake.log[0])

summaries = [json.loads(Path(p).read_text()) for p in snakemake.input]
ds = collect_hstop(summaries, d=snakemake.params.d)
ds.attrs.update(granflow_version=__version__, liggghts_version=liggghts_run.version(),
                config=json.dumps(snakemake.params.config_subset, sort_keys=True))
write_dataset(ds, snakemake.output[0])
