rule reduce_profiles:
    input:
        manifest=f"results/scenes/{SCENE}/run/manifest.json",
    output:
        f"results/scenes/{SCENE}/profiles.nc",
    params:
        bin_width_over_d=config["profiles"]["bin_width_over_d"],
        config_subset=scene_config_subset,
    resources:
        mem_mb=1000,
    log:
        f"logs/reduce_profiles/{SCENE}.log",
    benchmark:
        f"benchmarks/reduce_profiles/{SCENE}.tsv"
    script:
        "../scripts/reduce_profiles.py"
