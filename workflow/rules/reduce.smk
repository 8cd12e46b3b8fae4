# Reduction: a finished scene run's dumps -> its depth profiles, profiles.nc
# (granflow.run.reduction).
rule reduce_profiles:
    input:
        manifest=f"{RESULTS}/scenes/{SCENE}/run/manifest.json",
    output:
        f"{RESULTS}/scenes/{SCENE}/profiles.nc",
    log:
        f"{LOGS}/reduce_profiles/{SCENE}.log",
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
