# Fig. 1 measured: the flow/no-flow diagram in (theta, Gamma), `snakemake phase` (not in
# `all`: see docs/explanation/phase.md for its cost). One job per chain (h, theta, protocol, seed) runs
# its Gamma search probe by probe (granflow.run.phase.GammaChain on the chain machine,
# granflow.run.chain_run, as the h_stop chains); a killed job resumes at its last finished probe.
from granflow.model import phase as granflow_phase

PHASE_CHAINS = {c.name: c for c in granflow_phase.chains(config)}
PHASE_CHAIN = "h~{h}/theta~{theta}/protocol~{protocol}/seed~{seed}"


wildcard_constraints:
    h=sweep.NUMBER_RE,
    protocol="rest|flow",
    seed=r"[0-9]+",


rule phase:
    input:
        [f"{RESULTS}/phase/{name}/phase.json" for name in PHASE_CHAINS],  # redone when deleted
        f"{RESULTS}/phase/phase.nc",
        expand(f"{RESULTS}/figures/fig01.{{ext}}", ext=["png", "pdf"]),


rule phase_chain:
    output:
        f"{RESULTS}/phase/{PHASE_CHAIN}/phase.json",
    log:
        f"{LOGS}/phase_chain/{PHASE_CHAIN}.log",
    benchmark:
        benchmark_file("phase_chain", PHASE_CHAIN)
    threads: granflow_phase.ranks(config)
    resources:
        mem_mb=1000,
    params:
        chain=lambda wc: granflow_phase.chain_from_wildcards(config, wc).__dict__,
        config_subset=granflow_phase.chain_config(config),
        out_dir=lambda wc: f"{RESULTS}/phase/{granflow_phase.chain_from_wildcards(config, wc).name}",
    script:
        "../scripts/phase_chain.py"


rule collect_phase:
    input:
        [f"{RESULTS}/phase/{name}/phase.json" for name in PHASE_CHAINS],
    output:
        f"{RESULTS}/phase/phase.nc",
    log:
        f"{LOGS}/collect_phase.log",
    benchmark:
        benchmark_file("collect_phase")
    localrule: True
    params:
        config_subset=granflow_phase.config_subset(config),
    script:
        "../scripts/phase_collect.py"


rule plot_fig01:
    input:
        phase=f"{RESULTS}/phase/phase.nc",
        hstop=hstop_input,
    output:
        png=report(
            f"{RESULTS}/figures/fig01.png",
            category="Phase diagram",
            labels={"figure": "fig01"},
            caption="../report/fig01.rst",
        ),
        pdf=f"{RESULTS}/figures/fig01.pdf",
    log:
        f"{LOGS}/plot_figure/fig01.log",
    benchmark:
        benchmark_file("plot_fig01")
    localrule: True
    script:
        "../scripts/phase_figure.py"
