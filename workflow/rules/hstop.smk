# h_stop search (Section 3.1): a chain of checkpoints unrolled by iteration number. Step k
# reads the chain of step k-1, runs one probe and writes the chain after it
# (granflow.run.hstop_chain, on the chain machine of granflow.run.chain_run); hstop_summary
# asks for one step at a time (one checkpoints.get() per step), so a dry run shows where the
# search stands and a rerun continues it. A chain reads its neighbours' step files (guess and
# warm start) when they are there and never waits for them: the priorities start the chains
# in granflow.run.hstop_search.chain_order, so that neighbours finish early.
checkpoint hstop_step:
    input:
        previous=hstop_previous_step,
    output:
        f"{RESULTS}/hstop/{HSTOP_CASE}/step~{{k}}.json",
    log:
        f"{LOGS}/hstop_step/{HSTOP_CASE}/step~{{k}}.log",
    benchmark:
        benchmark_file("hstop_step", f"{HSTOP_CASE}/step~{{k}}")
    # the chains are the run's long poles (one probe after another): start them first and
    # let the scenes fill the cores around them, so that no core idles at the tail
    priority: hstop_priority
    threads: hstop_threads
    resources:
        mem_mb=1000,
    params:
        scene=hstop_scene_params,
        range=hstop_range,
        protocol=config["hstop"]["protocol"],
        settings=sweep.hstop_settings(config),
        probe_root=lambda wc: f"{RESULTS}/hstop/{hstop_run(wc).name}",
        neighbours=hstop_neighbours,
    script:
        "../scripts/hstop_step.py"


rule hstop_summary:
    input:
        hstop_last_step,
    output:
        f"{RESULTS}/hstop/{HSTOP_CASE}/hstop.json",
    log:
        f"{LOGS}/hstop_summary/{HSTOP_CASE}.log",
    benchmark:
        benchmark_file("hstop_summary", HSTOP_CASE)
    localrule: True
    params:
        case=lambda wc: hstop_case(wc).__dict__,
        seed=lambda wc: hstop_run(wc).seed,
        tolerance_over_d=config["hstop"]["tolerance_over_d"],
    script:
        "../scripts/hstop_summary.py"


rule collect_hstop:
    input:
        hstop_files(f"{RESULTS}/hstop/{{case}}/hstop.json"),
    output:
        HSTOP_TARGET,
    log:
        f"{LOGS}/collect_hstop.log",
    benchmark:
        benchmark_file("collect_hstop")
    localrule: True
    params:
        d=config["material"]["d"],
        config_subset={"hstop": config["hstop"], "material": config["material"]},
    script:
        "../scripts/collect_hstop.py"
