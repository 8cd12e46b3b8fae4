"""Snakemake adapter: run one scene through LIGGGHTS (granflow.run.simulate).

MPI: the `mpi` resource (set by common.smk only for more than one rank) names the launcher,
`srun` under SLURM, `mpirun` locally; an explicit GRANFLOW_MPIRUN in the environment wins.
Under SLURM the rank count is the job's `tasks` (the ranks SLURM allocated, maybe across
nodes); locally it is the job's threads, which Snakemake caps at --cores.
"""

import os
from pathlib import Path

from granflow.core import joblog
from granflow.model.scene import Scene
from granflow.run.simulate import simulate
from granflow.run.steady import controller_for

# die_with_job: a job whose Snakemake is killed stops writing its run directory
log = joblog.start(snakemake.log[0], die_with_job=True)

launcher = snakemake.resources.get("mpi")
ranks = snakemake.threads
if launcher:
    os.environ.setdefault("GRANFLOW_MPIRUN", launcher)
    if os.environ.get("SLURM_JOB_ID"):
        ranks = int(snakemake.resources.get("tasks", ranks))  # what SLURM allocated
if ranks == 1:
    # In a SLURM job step (the plugin runs a one-rank job under `srun -n1`) OpenMPI would
    # join the step's PMIx/PMI rank 0: the first LIGGGHTS run does, the next one dies in
    # MPI_Init. A one-rank LIGGGHTS is an MPI singleton: hide the step from it.
    for var in [v for v in os.environ if v.startswith(("PMIX_", "PMI_", "SLURM_"))]:
        del os.environ[var]
print(f"simulate: {ranks} MPI rank(s)"
      + (f" with {os.environ['GRANFLOW_MPIRUN']!r}" if ranks > 1 else ""), flush=True)

scene = Scene.from_dict({**snakemake.params.scene, "mpi_ranks": ranks})
run_dir = Path(snakemake.output[0]).parent
simulate(scene, run_dir, controller=controller_for(snakemake.params.steady),
         scene_name=snakemake.params.name,
         log=log)
