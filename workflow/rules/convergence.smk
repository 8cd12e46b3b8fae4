# Convergence study (granflow.studies.convergence): one numerical knob at a time on a small base, the
# observables' error against the most expensive variant, and the cost. Not part of `all`:
#     snakemake --cores 2 convergence
# Each job simulates in its own directory under results/convergence/jobs/<job>/ with
# granflow.run.simulate (granflow.run.reduction reduces, granflow.run.hstop probes), one rank each.
wildcard_constraints:
    cjob="|".join(re.escape(name) for name in CONV_JOBS),


rule convergence_job:
    input:
        unpack(convergence_job_input),
    output:
        f"{CONV_DIR}/jobs/{{cjob}}/rows.json",
    log:
        f"{LOGS}/convergence_job/{{cjob}}.log",
    benchmark:
        benchmark_file("convergence_job", "{cjob}")
    threads: 1
    resources:
        mem_mb=1000,
    params:
        job=lambda wc: CONV_JOBS[wc.cjob].__dict__,
        config=convergence_config(),
    script:
        "../scripts/convergence_job.py"


rule convergence_table:
    input:
        [f"{CONV_DIR}/jobs/{name}/rows.json" for name in CONV_JOBS],
    output:
        CONV_OUTPUTS,
    log:
        f"{LOGS}/convergence_table.log",
    benchmark:
        benchmark_file("convergence_table")
    params:
        convergence=config["convergence"],
    script:
        "../scripts/convergence_table.py"


rule convergence:
    input:
        CONV_OUTPUTS,
    localrule: True
