"""Snakemake adapter: Snakemake's --report on this workflow, with the same resolved config."""

import subprocess
import sys
from pathlib import Path

import yaml

log = open(snakemake.log[0], "a", buffering=1)
out = Path(snakemake.output[0])
config_file = out.with_name("config.yaml")
config_file.write_text(yaml.safe_dump(dict(snakemake.params.config)))
cmd = [sys.executable, "-m", "snakemake", "-s", str(snakemake.params.snakefile),
       "-d", str(Path.cwd()), "--nolock", "--configfile", str(config_file),
       "--report", str(out.with_name(out.name + ".part.html")),
       "all", "report_tables"]  # the figures of `all` and the tables
subprocess.run(cmd, check=True, stdout=log, stderr=log)
out.with_name(out.name + ".part.html").replace(out)
