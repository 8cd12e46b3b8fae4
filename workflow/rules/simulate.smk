rule simulate:
    output:
        f"results/scenes/{SCENE}/run/manifest.json",
    params:
        scene=scene_params,
        name=lambda wc: point(wc).name,
        steady=config["steady"],
    threads: scene_threads
    resources:
        mem_mb=1000,
        # MPI: under SLURM `tasks` ranks launched by `mpi` (srun); see scene_mpi
        tasks=scene_threads,
        mpi=scene_mpi,
        cpus_per_task=scene_cpus_per_task,
    log:
        f"logs/simulate/{SCENE}.log",
    benchmark:
        f"benchmarks/simulate/{SCENE}.tsv"
    script:
        "../scripts/simulate.py"
