# The reproduction report (issue 9): `snakemake --cores 2 report` writes the tables, then
# Snakemake's own --report collects them with every figure into one self-contained HTML file.


report: "../report/workflow.rst"


rule report_tables:
    input:
        fits="results/tables/fits.csv",
        profiles=scene_files("results/scenes/{scene}/profiles.nc"),
        figures=ANALYSIS_TARGETS + (["results/figures/fig02.png"] if FIG02_SCENE else []),
    output:
        fits=report(
            "results/report/fits.html",
            caption="../report/fits.rst",
            category="Tables",
            labels={"table": "fits"},
        ),
        runs=report(
            "results/report/runs.html",
            caption="../report/runs.rst",
            category="Tables",
            labels={"table": "runs"},
        ),
        cost=report(
            "results/report/cost.html",
            caption="../report/cost.rst",
            category="Tables",
            labels={"table": "cost"},
        ),
        page=report(
            "results/report/index.html",
            caption="../report/workflow.rst",
            category="Tables",
            labels={"table": "one page: figures and fits"},
        ),
    log:
        "logs/report_tables.log",
    benchmark:
        "benchmarks/report_tables/report_tables.tsv"
    params:
        convergence="results/convergence/convergence.csv",
    script:
        "../scripts/report_tables.py"


rule report:
    input:
        rules.report_tables.output,
    output:
        "results/report/report.html",
    log:
        "logs/report.log",
    params:
        config=lambda wc: config,
        snakefile=workflow.main_snakefile,
    script:
        "../scripts/report.py"


# cheap aggregation and plotting jobs run where Snakemake runs, never as cluster jobs
localrules:
    hstop_summary,
    collect_hstop,
    collect_sweep,
    fit_laws,
    plot_gravity_figure,
    plot_vibration_figure,
    report_tables,
    report,
