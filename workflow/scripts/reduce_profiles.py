"""Snakemake adapter: reduce one scene's dumps into profiles.nc (granflow.run.reduction).

A finished run whose kept dumps are damaged (deleted, truncated) is not reduced: its
manifest.json, the simulate rule's output, is removed so that the next `snakemake` redoes
the run (granflow.run.simulate verifies every recorded segment and redoes a damaged one),
and the job ends with one line naming the file.
"""

import sys
from pathlib import Path

from granflow.core import joblog
from granflow.engine.verify import IncompleteOutputError
from granflow.run.reduction import check_kept_dumps, reduce_run

log = joblog.start(snakemake.log[0])

manifest = Path(snakemake.input.manifest)
try:
    check_kept_dumps(manifest)
except (IncompleteOutputError, OSError) as err:
    manifest.unlink(missing_ok=True)
    message = (f"reduce_profiles: {err}: a kept dump of this finished run is damaged; "
               f"{manifest} is removed, so the next `snakemake` redoes the run")
    for stream in (sys.stderr, sys.__stderr__):  # the job's log and Snakemake's output
        print(message, file=stream, flush=True)
    sys.exit(1)

reduce_run(manifest, snakemake.output[0],
           bin_width_over_d=snakemake.params.bin_width_over_d,
           config_subset=snakemake.params.config_subset)
