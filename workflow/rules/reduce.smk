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
        config_subset=scene_config_subset,
    script:
        "../scripts/reduce_profiles.py"
