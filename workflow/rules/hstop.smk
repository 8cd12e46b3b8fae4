# h_stop search (Section 3.1): a chain of checkpoints unrolled by iteration number. Step k
# reads the bracket of step k-1, runs one probe and writes the new bracket; hstop_summary
# asks for one step at a time (one checkpoints.get() per step), so a dry run shows where the
# search stands and a rerun continues it. A chain reads its neighbours' step files (guess and
# warm start) when they are there and never waits for them: the priorities start the chains
# in granflow.run.hstop_search.chain_order, so that neighbours finish early.
from granflow.run.hstop_search import chain_order as hstop_chain_order


def hstop_same_bed(a, b):
    """Two cases on one bed: same lambda and (with a seeds axis) the same seed."""
    return a.lambda_over_d == b.lambda_over_d and getattr(a, "seed", None) == getattr(
        b, "seed", None
    )


def hstop_neighbours(wildcards):
    """The other chains on the case's bed: theta, Gamma and step directory of each."""
    me = hstop_case(wildcards)
    return [
        {"theta": c.theta, "gamma": c.gamma, "root": f"results/hstop/{c.name}"}
        for c in HSTOP_CASES.values()
        if c.name != me.name and hstop_same_bed(c, me)
    ]


HSTOP_ORDER = hstop_chain_order([(c.theta, c.gamma) for c in HSTOP_CASES.values()])
HSTOP_RANK = {list(HSTOP_CASES)[i]: rank for rank, i in enumerate(HSTOP_ORDER)}


def hstop_priority(wildcards):
    """50 + how early the case's chain should run: above every scene (the chains are the
    run's long poles), the first chain of hstop_chain_order highest."""
    return 50 + len(HSTOP_RANK) - HSTOP_RANK[hstop_case(wildcards).name]


checkpoint hstop_step:
    input:
        previous=hstop_previous_step,
    output:
        f"results/hstop/{HSTOP_CASE}/step~{{k}}.json",
    log:
        f"logs/hstop_step/{HSTOP_CASE}/step~{{k}}.log",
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
        probe={
            k: config["hstop"][k]
            for k in ("threshold", "window", "probe_time", "tolerance_over_d")
        },
        probe_root=lambda wc: f"results/hstop/{hstop_case(wc).name}",
        neighbours=hstop_neighbours,
    script:
        "../scripts/hstop_step.py"


rule hstop_summary:
    input:
        hstop_last_step,
    output:
        f"results/hstop/{HSTOP_CASE}/hstop.json",
    log:
        f"logs/hstop_summary/{HSTOP_CASE}.log",
    benchmark:
        benchmark_file("hstop_summary", HSTOP_CASE)
    localrule: True
    params:
        case=lambda wc: hstop_case(wc).__dict__,
        tolerance_over_d=config["hstop"]["tolerance_over_d"],
    script:
        "../scripts/hstop_summary.py"


rule collect_hstop:
    input:
        hstop_files("results/hstop/{case}/hstop.json"),
    output:
        HSTOP_TARGET,
    log:
        "logs/collect_hstop.log",
    benchmark:
        benchmark_file("collect_hstop")
    localrule: True
    params:
        d=config["material"]["d"],
        config_subset={"hstop": config["hstop"], "material": config["material"]},
    script:
        "../scripts/collect_hstop.py"
