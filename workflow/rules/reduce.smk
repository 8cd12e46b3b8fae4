rule reduce_profiles:
    input:
        manifest="results/scenes/" + SCENE + "/run/manifest.json",
    output:
        "results/scenes/" + SCENE + "/profiles.nc",
    params:
        bin_width_over_d=config["profiles"]["bin_width_over_d"],
    resources:
        mem_mb=1000,
    log:
        "logs/reduce_profiles/" + SCENE + ".log",
    benchmark:
        "benchmarks/reduce_profiles/" + SCENE + ".tsv"
    script:
        "../scripts/reduce_profiles.py"
