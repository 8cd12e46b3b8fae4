# The reproduction report: `all` (and `snakemake --cores 2 report`) writes the report's pages
# (granflow.present.report, from the inputs listed here, nothing else): the one-page index
# results/report/index.html (every figure, what went wrong and the fit table, linking the
# other pages) and the fits, runs and cost tables. Snakemake's own self-contained HTML report, which collects those
# pages with every figure, is the user's command, not a job (a job does not start Snakemake):
#     snakemake --report results/report/report.html all report


report: "../report/workflow.rst"


rule report_tables:
    input:
        fits=f"{RESULTS}/tables/fits.csv",
        profiles=scene_files(f"{RESULTS}/scenes/{{scene}}/profiles.nc"),
        figures=ANALYSIS_TARGETS + ([f"{RESULTS}/figures/fig02.png"] if FIG02_SCENE else []),
        benchmarks=report_benchmarks,
    output:
        fits=report(
            f"{RESULTS}/report/fits.html",
            caption="../report/fits.rst",
            category="Tables",
            labels={"table": "fits"},
        ),
        runs=report(
            f"{RESULTS}/report/runs.html",
            caption="../report/runs.rst",
            category="Tables",
            labels={"table": "runs"},
        ),
        cost=report(
            f"{RESULTS}/report/cost.html",
            caption="../report/cost.rst",
            category="Tables",
            labels={"table": "cost"},
        ),
        page=report(
            f"{RESULTS}/report/index.html",
            caption="../report/workflow.rst",
            category="Tables",
            labels={"table": "one page: figures and fits"},
        ),
    log:
        f"{LOGS}/report_tables.log",
    benchmark:
        benchmark_file("report_tables")
    localrule: True
    params:
        # the one file read but not an input: the convergence study is not part of `all`
        # and is shown only when it has been run (as an input, the report would start it)
        convergence=CONV_OUTPUTS[0],
        # what went wrong (granflow.present.report.run_problems), also on the index page
        problems=sweep.Digest(
            results=RESULTS, logs=LOGS, scenes=list(RUNS), chains=list(HSTOP_RUNS)
        ),
        # the paper's figures the study's grid does not feed: not written, said once
        not_drawn=[f for f in granflow_registry.FIGURES if f not in FED_FIGURES],
    script:
        "../scripts/report_tables.py"


rule headline:
    input:
        fits=f"{RESULTS}/tables/fits.csv",
        fits_nc=f"{RESULTS}/fits/fits.nc",
        figures=expand(f"{RESULTS}/figures/{{fig}}.png", fig=HEADLINE_FIGURES),
    output:
        headline=HEADLINE_MD,
        thumbnails=expand(f"{RESULTS}/report/{{fig}}.png", fig=HEADLINE_FIGURES),
    log:
        f"{LOGS}/headline.log",
    benchmark:
        benchmark_file("headline")
    localrule: True
    params:
        fidelity=config["fidelity"],
        # the project's own realizations: the command line names seeds only where they differ
        default_seeds=DEFAULT_SEEDS,
    script:
        "../scripts/headline.py"


rule report:
    input:
        rules.report_tables.output,
    localrule: True
