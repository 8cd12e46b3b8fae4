# Ablation (granflow.studies.ablation): which set-up knob (moving floor, torsion torque, dt, bed
# coverage) moves which of the paper's laws. Not part of `all`:
#     snakemake --cores 2 ablation
# The variant "default" is the default sweep: its scenes and h_stop chains are the main
# workflow's where its grid has them (the rest run under results/ablation/default/). Every
# other variant runs the ablation rows (and its Gamma = 0 h_stop chains when it lists parts
# [flowrule]) under results/ablation/<variant>/.
rule ablation_scene:
    output:
        f"{ABL_DIR}/{{variant}}/scenes/{ABL_SCENE}/profiles.nc",
    log:
        f"{LOGS}/ablation_scene/{{variant}}/{ABL_SCENE}.log",
    benchmark:
        benchmark_file("ablation_scene", f"{{variant}}/{ABL_SCENE}")
    threads: lambda wc: sweep.ranks(config, ablation_point(wc).n)
    resources:
        mem_mb=1000,
    params:
        scene=lambda wc: sweep.Digest(sweep.scene_params(ablation_config(wc), ablation_point(wc))),
        name=lambda wc: f"ablation {wc.variant} {ablation_point(wc).name}",
        steady=config["steady"],
        bin_width_over_d=config["profiles"]["bin_width_over_d"],
    script:
        "../scripts/ablation_scene.py"


rule ablation_hstop:
    output:
        f"{ABL_DIR}/{{variant}}/hstop/{ABL_CASE}/hstop.json",
    log:
        f"{LOGS}/ablation_hstop/{{variant}}/{ABL_CASE}.log",
    benchmark:
        benchmark_file("ablation_hstop", f"{{variant}}/{ABL_CASE}")
    threads: hstop_threads
    resources:
        mem_mb=1000,
    params:
        chain=lambda wc: granflow_ablation.hstop_chain_params(
            config, ABL_VARIANTS[wc.variant], ablation_case(wc)
        ),
        case=lambda wc: ablation_case(wc).__dict__,
        hstop=lambda wc: granflow_ablation.hstop_settings(config, ABL_VARIANTS[wc.variant]),
    script:
        "../scripts/ablation_hstop.py"


rule ablation_table:
    input:
        ablation_inputs,
    output:
        csv=ABL_OUTPUTS[0],
        png=ABL_OUTPUTS[1],
        md=f"{ABL_DIR}/ablation.md",
    log:
        f"{LOGS}/ablation_table.log",
    benchmark:
        benchmark_file("ablation_table")
    params:
        files=sweep.Digest({vid: ablation_files(vid) for vid in ABL_VARIANTS}),
        variants={vid: v.__dict__ for vid, v in ABL_VARIANTS.items()},
        knobs={vid: granflow_ablation.knob_columns(config, v) for vid, v in ABL_VARIANTS.items()},
        points=sweep.Digest({vid: ablation_points(vid) for vid in ABL_VARIANTS}),
        d=config["material"]["d"],
    script:
        "../scripts/ablation_table.py"


rule ablation:
    input:
        ABL_OUTPUTS,
    localrule: True
