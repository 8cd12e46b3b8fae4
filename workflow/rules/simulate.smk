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
    log:
        f"logs/simulate/{SCENE}.log",
    benchmark:
        f"benchmarks/simulate/{SCENE}.tsv"
    script:
        "../scripts/simulate.py"
