rule reduce_profiles:
    input:
        manifest=f"results/scenes/{SCENE}/run/manifest.json",
    output:
        f"results/scenes/{SCENE}/profiles.nc",
    log:
        f"logs/reduce_profiles/{SCENE}.log",
    benchmark:
        benchmark_file("reduce_profiles", SCENE)
    resources:
        mem_mb=1000,
    params:
        bin_width_over_d=config["profiles"]["bin_width_over_d"],
        # what made the scene's result only (a renamed row or a log knob reruns nothing)
        config_subset=lambda wc: granflow_config.result_subset(scene_config_subset(wc)),
    script:
        "../scripts/reduce_profiles.py"
