# Analysis: collect every scene into the sweep dataset, fit the paper's laws, draw Figs. 3-13.
# granflow.reduce.collect, granflow.analysis.sweep_fits and granflow.present.figures do the work; scripts are adapters.


rule collect_sweep:
    input:
        profiles=scene_files(f"{RESULTS}/scenes/{{scene}}/profiles.nc"),
    output:
        f"{RESULTS}/sweep/sweep.nc",
    log:
        f"{LOGS}/collect_sweep.log",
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
        sweep=f"{RESULTS}/sweep/sweep.nc",
        hstop=hstop_input,
    output:
        csv=f"{RESULTS}/tables/fits.csv",
        nc=f"{RESULTS}/fits/fits.nc",
    log:
        f"{LOGS}/fit_laws.log",
    benchmark:
        benchmark_file("fit_laws")
    localrule: True
    resources:
        mem_mb=1000,
    params:
        include_unsteady=config["analysis"]["include_unsteady"],
        # the study's own h_stop dataset, as the messages of the fits name it
        hstop_file=f"{RESULTS}/hstop/hstop.nc",
    script:
        "../scripts/fit_laws.py"


rule plot_gravity_figure:
    input:
        sweep=f"{RESULTS}/sweep/sweep.nc",
        fits=f"{RESULTS}/fits/fits.nc",
        hstop=hstop_input,
    output:
        png=report(
            f"{RESULTS}/figures/{{fig}}.png",
            category="Gravity-driven regime",
            subcategory="{fig}",
            labels={"figure": "{fig}"},
            caption="../report/figure.rst",
        ),
        pdf=f"{RESULTS}/figures/{{fig}}.pdf",
    log:
        f"{LOGS}/plot_figure/{{fig}}.log",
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
        sweep=f"{RESULTS}/sweep/sweep.nc",
        fits=f"{RESULTS}/fits/fits.nc",
        hstop=hstop_input,
    output:
        png=report(
            f"{RESULTS}/figures/{{fig}}.png",
            category="Vibration-driven regime",
            subcategory="{fig}",
            labels={"figure": "{fig}"},
            caption="../report/figure.rst",
        ),
        pdf=f"{RESULTS}/figures/{{fig}}.pdf",
    log:
        f"{LOGS}/plot_figure/{{fig}}.log",
    benchmark:
        benchmark_file("plot_vibration_figure", "{fig}")
    wildcard_constraints:
        fig="fig0[89]|fig1[0-3]",
    localrule: True
    resources:
        mem_mb=1000,
    script:
        "../scripts/plot_figure.py"
