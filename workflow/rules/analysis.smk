# Analysis: collect every scene into the sweep dataset, fit the paper's laws, draw Figs. 3-13.
# granflow.reduce.collect, granflow.analysis.sweep_fits and granflow.present.figures do the work; scripts are adapters.


rule collect_sweep:
    input:
        profiles=scene_files("results/scenes/{scene}/profiles.nc"),
    output:
        "results/sweep/sweep.nc",
    log:
        "logs/collect_sweep.log",
    benchmark:
        benchmark_file("collect_sweep")
    localrule: True
    resources:
        mem_mb=2000,
    params:
        points=sweep_points(),
    script:
        "../scripts/collect_sweep.py"


rule fit_laws:
    input:
        sweep="results/sweep/sweep.nc",
        hstop=hstop_input,
    output:
        csv="results/tables/fits.csv",
        nc="results/fits/fits.nc",
    log:
        "logs/fit_laws.log",
    benchmark:
        benchmark_file("fit_laws")
    localrule: True
    resources:
        mem_mb=1000,
    params:
        include_unsteady=config["analysis"]["include_unsteady"],
    script:
        "../scripts/fit_laws.py"


rule plot_gravity_figure:
    input:
        sweep="results/sweep/sweep.nc",
        fits="results/fits/fits.nc",
        hstop=hstop_input,
    output:
        png=report(
            "results/figures/{fig}.png",
            category="Gravity-driven regime",
            subcategory="{fig}",
            labels={"figure": "{fig}"},
            caption="../report/figure.rst",
        ),
        pdf="results/figures/{fig}.pdf",
    log:
        "logs/plot_figure/{fig}.log",
    benchmark:
        benchmark_file("plot_gravity_figure", "{fig}")
    wildcard_constraints:
        fig="fig0[3-7]",
    localrule: True
    resources:
        mem_mb=1000,
    script:
        "../scripts/plot_figure.py"


rule plot_vibration_figure:
    input:
        sweep="results/sweep/sweep.nc",
        fits="results/fits/fits.nc",
        hstop=hstop_input,
    output:
        png=report(
            "results/figures/{fig}.png",
            category="Vibration-driven regime",
            subcategory="{fig}",
            labels={"figure": "{fig}"},
            caption="../report/figure.rst",
        ),
        pdf="results/figures/{fig}.pdf",
    log:
        "logs/plot_figure/{fig}.log",
    benchmark:
        benchmark_file("plot_vibration_figure", "{fig}")
    wildcard_constraints:
        fig="fig0[89]|fig1[0-3]",
    localrule: True
    resources:
        mem_mb=1000,
    script:
        "../scripts/plot_figure.py"
