"""Snakemake adapter: one scene of an ablation variant -> its profiles.nc (granflow.run.simulate,
granflow.run.runs), in a run directory beside the output."""

import sys
from pathlib import Path

from granflow.model.scene import Scene
from granflow.run.runs import controller_for, reduce_run
from granflow.run.simulate import die_with, job_pid, simulate

die_with(job_pid())

log = open(snakemake.log[0], "a", buffering=1)
sys.stdout = sys.stderr = log

scene = Scene.from_dict({**snakemake.params.scene, "mpi_ranks": snakemake.threads})
out = Path(snakemake.output[0])
manifest = simulate(scene, out.parent / "run", controller=controller_for(scene, snakemake.params.steady),
                    scene_name=snakemake.params.name, log=lambda line: print(line, flush=True))
reduce_run(out.parent / "run" / "manifest.json", out,
           bin_width_over_d=snakemake.params.bin_width_over_d,
           config_subset={"scene": snakemake.params.scene, "steady": snakemake.params.steady})
print(f"{out}: {'steady' if manifest['steady'] else 'NOT steady'} ({manifest['verdict']['reason']})")
