# The workflow profile for the common case, a local run (Snakemake loads profiles/default/
# beside the Snakefile by itself): `.venv/bin/snakemake` alone runs the sweep on 2 cores.
# A command-line flag overrides a key here (`--cores 8`); `--workflow-profile none` skips it.
#
# Snakemake loads this profile also next to a `--profile` and lets its keys win, so it sets
# nothing a cluster profile needs otherwise: no jobs, retries, latency or resources. `cores`
# would cap every job's threads under SLURM (the h_stop chains' MPI ranks) at 2, so a
# cluster run skips this profile: `--profile profiles/slurm --workflow-profile none`
# (the workflow refuses a SLURM run that inherits these cores: granflow.engine.launch).
cores: 2                   # the machine the quick preset is sized for (config/presets/quick.yaml)
show-failed-logs: true     # a failed job prints its log (LIGGGHTS' own error is in it)
rerun-incomplete: true     # after Ctrl-C or a crash the interrupted jobs run again; a
                           # simulate job continues from its last finished segment
