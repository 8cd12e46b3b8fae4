"""Snakemake adapter: one (rung, seed) of the fidelity ladder as its own nested study ->
its fits.nc and measured cost.json (granflow.studies.ladder)."""

import shutil
import subprocess
import sys
from pathlib import Path

from granflow.analysis import fit_store, sweep_fits
from granflow.core import joblog
from granflow.core.atomic import atomic_write_text, replacing
from granflow.studies import ladder

log = joblog.start(snakemake.log[0], die_with_job=True)

rung = ladder.rung(snakemake.wildcards.rung)
seed = int(snakemake.wildcards.seed)
workdir = Path(snakemake.output.fits).parent
# the ladder's study, which names the nested run's too (not a param: it is in the path)
study = snakemake.config.get("study")
results = workdir / ladder.nested_results(study)
cmd = ladder.study_command(rung, seed, snakemake=[sys.executable, "-m", "snakemake"],
                           snakefile=snakemake.params.snakefile,
                           configfiles=snakemake.params.configfiles, workdir=workdir,
                           cores=snakemake.threads, study=study)
print("running", " ".join(cmd), flush=True)
with open(snakemake.log[0], "a") as out:
    done = subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT)
if done.returncode != 0:
    raise RuntimeError(f"the nested study of rung {rung.name} seed {seed} failed "
                       f"(exit {done.returncode}); its log is above, its files in {workdir}")

if rung.parts == "hstop":  # no scene, no sweep: the h_stop laws fitted here
    hstop = sweep_fits.open_hstop([results / "hstop" / "hstop.nc"])
    fits = ladder.fit_hstop_only(hstop)
    fit_store.write_fits(fits, str(results / "tables" / "fits.csv"), snakemake.output.fits)
else:
    with replacing(snakemake.output.fits) as tmp:
        shutil.copyfile(results / "fits" / "fits.nc", tmp)
cost = ladder.measured_cost(results / "benchmarks", runs_dir=results)
atomic_write_text(snakemake.output.cost, ladder.cost_json(cost))
print(f"rung {rung.name} seed {seed}: {cost['run_core_hours']:.3f} core-hours held by "
      f"{int(cost['n_runs'])} runs ({cost['particle_steps']:.3g} particle-steps), "
      f"{cost['core_hours']:.3f} CPU core-hours sampled over {int(cost['n_jobs'])} jobs")
