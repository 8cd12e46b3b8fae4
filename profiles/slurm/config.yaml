# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm >= 2.8:
# `GRANFLOW_EXTRAS=slurm bash setup.sh`). Use:
#   snakemake --profile profiles/slurm --workflow-profile none
# (`none`: Snakemake would also load profiles/default, the local run's, whose `cores: 2`
# caps every job's threads; the workflow refuses that: granflow.engine.launch.)
#
# Partition and account are the user's: add `slurm_partition=<p>` (and `slurm_account=<a>`)
# to default-resources in a profile of your own, or on the command line:
#   --default-resources slurm_partition=<p> slurm_account=<a>
# (a command-line --default-resources replaces the list below; repeat what you keep).
#
# MPI: each simulate job gets `tasks` = its rank count (granflow.engine.launch)
# (config `parallel`: one rank per beads_per_rank beads, at most max_ranks) and, when that
# is more than one, `mpi: srun` and one CPU per task; LIGGGHTS then runs as
# `srun -n <tasks> liggghts ...` inside the allocation. Set GRANFLOW_MPIRUN in the
# submitting shell (SLURM passes the environment on) for another launcher, e.g.
# GRANFLOW_MPIRUN="srun --mpi=pmix" or GRANFLOW_MPIRUN=mpirun.
executor: slurm
jobs: 100                  # jobs queued at once
latency-wait: 60           # shared file systems show outputs late
retries: 1                 # a killed simulate job continues from its last finished segment
rerun-incomplete: true
printshellcmds: true

default-resources:
  runtime: 60              # minutes
  mem_mb_per_cpu: 1000

set-resources:
  simulate:
    runtime: 720           # a paper-preset scene: hours (see `granflow estimate`)
    mem_mb_per_cpu: 1500
  reduce_profiles:
    runtime: 60
    mem_mb_per_cpu: 4000   # the reducer holds one snapshot and the profile accumulators
