"""Snakemake adapter: the README's headline (granflow.present.report.headline) as this run
makes it: results/report/headline.md and the thumbnails beside it."""

from pathlib import Path

from granflow.core import joblog
from granflow.present import report

log = joblog.start(snakemake.log[0])

results = Path(snakemake.input.fits).parents[1]
commit, command = report.made_by(results, snakemake.params.default_seeds)
text = report.headline(results, Path(snakemake.output.headline).parent, commit=commit,
                       fidelity=snakemake.params.fidelity, command=command,
                       with_ablation=False)
log(f"headline of commit {commit}: {text.count(chr(10))} lines")
