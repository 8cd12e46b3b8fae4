"""Snakemake adapter: every variant's scenes and h_stop chains -> ablation.csv and its plot
(granflow.studies.ablation, granflow.present.figures.ablation)."""

import json
from pathlib import Path

from granflow.core import joblog
from granflow.core.atomic import atomic_write_text
from granflow.present.figures.ablation import ablation_figure
from granflow.studies import ablation

log = joblog.start(snakemake.log[0])

rows = []
for vid, files in snakemake.params.files.items():
    summaries = [json.loads(Path(p).read_text()) for p in files["hstop"]]
    rows += ablation.variant_rows(vid, snakemake.params.knobs[vid], snakemake.params.points[vid],
                                  files["profiles"], summaries, snakemake.params.d)
ablation.write_csv(rows, snakemake.output.csv)
ablation_figure(rows, snakemake.output.png)
atomic_write_text(snakemake.output.md, ablation.markdown(rows))
print(f"{len(rows)} rows for {len(snakemake.params.files)} variants")
