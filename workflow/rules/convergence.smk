# Convergence study (granflow.convergence): one numerical knob at a time on a small base, the
# observables' error against the most expensive variant, and the cost. Not part of `all`:
#     snakemake --cores 2 convergence
# Each job simulates in its own directory under results/convergence/jobs/<job>/ with
# granflow.simulate (and granflow.runs for reduction and h_stop probes), one rank each.
import re

from granflow import convergence as granflow_convergence

CONV_JOBS = {j.name: j for j in granflow_convergence.jobs(config)}
CONV_DIR = "results/convergence"
CONV_OUTPUTS = [f"{CONV_DIR}/convergence.csv", f"{CONV_DIR}/convergence.nc",
                f"{CONV_DIR}/error_vs_cost.png"]


wildcard_constraints:
    cjob="|".join(re.escape(name) for name in CONV_JOBS),


def convergence_job_input(wildcards):
    """A short run starts from the default gravity run's last restart."""
    if CONV_JOBS[wildcards.cjob].kind == "short":
        default = granflow_convergence.default_job(config, "gravity").name
        return {"default": f"{CONV_DIR}/jobs/{default}/rows.json"}
    return {}


rule convergence_job:
    input:
        unpack(convergence_job_input),
    output:
        f"{CONV_DIR}/jobs/{{cjob}}/rows.json",
    params:
        job=lambda wc: CONV_JOBS[wc.cjob].__dict__,
        convergence=config["convergence"],
        material=config["material"],
    threads: 1
    resources:
        mem_mb=1000,
    log:
        "logs/convergence_job/{cjob}.log",
    benchmark:
        "benchmarks/convergence_job/{cjob}.tsv"
    script:
        "../scripts/convergence_job.py"


rule convergence_table:
    input:
        [f"{CONV_DIR}/jobs/{name}/rows.json" for name in CONV_JOBS],
    output:
        CONV_OUTPUTS,
    params:
        convergence=config["convergence"],
    log:
        "logs/convergence_table.log",
    benchmark:
        "benchmarks/convergence_table.tsv"
    script:
        "../scripts/convergence_table.py"


rule convergence:
    input:
        CONV_OUTPUTS,
    localrule: True
