rule simulate:
    output:
        "results/scenes/" + SCENE + "/run/manifest.json",
    params:
        scene=scene_params,
        name=lambda wc: point(wc).name,
        steady=config["steady"],
    threads: scene_threads
    resources:
        mem_mb=1000,
    log:
        "logs/simulate/" + SCENE + ".log",
    benchmark:
        "benchmarks/simulate/" + SCENE + ".tsv"
    script:
        "../scripts/simulate.py"
