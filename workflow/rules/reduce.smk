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
        config_subset=scene_config_subset,
    script:
        "../scripts/reduce_profiles.py"
