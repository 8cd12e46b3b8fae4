"""Snakemake adapter: run one scene through LIGGGHTS (granflow.run.simulate).

The job's MPI launcher and ranks: granflow.engine.launch (the `mpi` resource, set only for
more than one rank; under SLURM the ranks are the job's `tasks`).
"""

from pathlib import Path

from granflow.core import joblog
from granflow.engine import launch
from granflow.model.scene import Scene
from granflow.run.simulate import simulate
from granflow.run.steady import controller_for

# die_with_job: a job whose Snakemake is killed stops writing its run directory
log = joblog.start(snakemake.log[0], die_with_job=True)

ranks = launch.prepare(snakemake.resources.get("mpi"), snakemake.threads,
                       snakemake.resources.get("tasks"))
print(launch.describe(ranks), flush=True)

scene = Scene.from_dict({**snakemake.params.scene, "mpi_ranks": ranks})
run_dir = Path(snakemake.output[0]).parent
simulate(scene, run_dir, controller=controller_for(snakemake.params.steady),
         scene_name=snakemake.params.name,
         log=log)
