"""Snakemake adapter: every (rung, seed) study's fits.nc and cost.json -> ladder.csv,
ladder.nc and the ladder figure (granflow.studies.ladder, granflow.present.figures.ladder)."""

import json

import xarray as xr

from granflow.core import joblog, provenance
from granflow.present.figures.ladder import ladder_figure
from granflow.studies import ladder

log = joblog.start(snakemake.log[0])

rungs, costs, priced = {}, {}, {}
for name, seeds in snakemake.params.rungs.items():
    r = ladder.rung(name)
    studies = []
    costs[name] = {}
    for seed in seeds:
        path = snakemake.params.study_files[name][str(seed)]
        with xr.open_dataset(path["fits"]) as ds:
            studies.append(ladder.read_fits(provenance.text_labels(ds.load()), seed=seed))
        with open(path["cost"]) as f:
            costs[name][seed] = json.load(f)
    rungs[name] = ladder.merge_studies(studies)
    priced[name] = ladder.priced(r, snakemake.params.configfile)
ds = ladder.ladder_dataset(rungs, costs, {r.name: r.knob for r in ladder.RUNGS}, priced)
provenance.write_dataset(ds, snakemake.output.nc)
ladder.write_csv(ds, snakemake.output.csv)
ladder_figure(ds, snakemake.output.png, formats=("png",))
for law, verdict in zip(ds["law"].values, ds["verdict"].values):
    print(f"{law}: {verdict}")
