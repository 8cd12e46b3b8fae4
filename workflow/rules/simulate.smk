# Simulation: one scene run through LIGGGHTS in segments until steady and averaged
# (granflow.run.simulate).
from granflow.core import schema as granflow_schema


rule simulate:
    output:
        f"{RESULTS}/scenes/{SCENE}/run/manifest.json",
    log:
        f"{LOGS}/simulate/{SCENE}.log",
    benchmark:
        benchmark_file("simulate", SCENE)
    threads: scene_threads
    resources:
        mem_mb=1000,
        # MPI: under SLURM `tasks` ranks launched by `mpi` (srun); see scene_mpi
        tasks=scene_threads,
        mpi=scene_mpi,
        cpus_per_task=scene_cpus_per_task,
    params:
        scene=scene_params,
        name=lambda wc: scene_run(wc).name,
        # the steady test's settings, numbers normalised (28.0 is 28: nothing reruns)
        steady=granflow_schema.result_part(config["steady"], granflow_schema.node("steady")),
    script:
        "../scripts/simulate.py"
