# Fig. 2: the paper's snapshot figure from the last kept atom dump of one scene run
# (granflow.present.snapshots), part of `all`. The run is the first seed's of the scene
# nearest the paper's (N = 62500, the smallest Gamma > 0), as
# granflow.present.figures.particles.fig02_scene picks it (FIG02_SCENE, common.smk);
# `granflow fig02 SCENE` draws any other.


rule fig02:
    input:
        manifest=f"{RESULTS}/scenes/{FIG02_SCENE}/run/manifest.json" if FIG02_SCENE else [],
    output:
        png=report(
            f"{RESULTS}/figures/fig02.png", category="Snapshot", caption="../report/fig02.rst"
        ),
        pdf=f"{RESULTS}/figures/fig02.pdf",
    log:
        f"{LOGS}/plot_figure/fig02.log",
    benchmark:
        benchmark_file("fig02")
    localrule: True
    script:
        "../scripts/plot_fig02.py"
