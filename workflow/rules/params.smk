# What a job gets: the run behind its wildcards, its parameters, threads and MPI launcher,
# and an h_stop chain's steps (functions only; the targets are built in common.smk).
from granflow.engine import launch


def scene_run(wildcards):
    if wildcards.scene not in RUNS:
        raise ValueError(f"scene {wildcards.scene} is not in the configured grid")
    return RUNS[wildcards.scene]


def scene_params(wildcards):
    r = scene_run(wildcards)
    return sweep.Digest(sweep.scene_params(sweep.for_seed(config, r.seed), r.point))


def scene_config_subset(wildcards):
    r = scene_run(wildcards)
    subset = sweep.scene_config_subset(config, r.point.name)
    return sweep.Digest({**subset, "seed": r.seed, "run": r.name})


def scene_threads(wildcards):
    return sweep.ranks(config, scene_run(wildcards).point.n)


def scene_mpi(wildcards):
    """The `mpi` resource of a simulate job (granflow.engine.launch.mpi_launcher)."""
    return launch.mpi_launcher(
        scene_threads(wildcards), getattr(workflow.executor_plugin, "name", None)
    )


def scene_cpus_per_task(wildcards):
    return launch.cpus_per_task(
        scene_threads(wildcards), getattr(workflow.executor_plugin, "name", None)
    )


def hstop_run(wildcards):
    if wildcards.case not in HSTOP_RUNS:
        raise ValueError(f"h_stop case {wildcards.case} is not in the configured hstop grid")
    return HSTOP_RUNS[wildcards.case]


def hstop_case(wildcards):
    """The (theta, Gamma, d/lambda) of the chain (its run: hstop_run)."""
    return hstop_run(wildcards).case


def hstop_range(wildcards):
    return sweep.hstop_range(config)


def hstop_scene_params(wildcards):
    """Physical parameters of the chain's probes (N is set per probe), with its seed."""
    r = hstop_run(wildcards)
    return sweep.Digest(sweep.hstop_scene_params(sweep.for_seed(config, r.seed), r.case))


def hstop_threads(wildcards):
    return sweep.hstop_ranks(config)


def hstop_previous_step(wildcards):
    k = int(wildcards.k)
    if k == 0:
        return []
    return f"{RESULTS}/hstop/{hstop_run(wildcards).name}/step~{k - 1}.json"


def hstop_chain(name):
    """The steps of a chain's bisection so far, [0, 1, ..., last]: one checkpoint get() per
    step, each on the step before (a step still to run stops the unrolling there)."""
    import json

    steps = []
    for k in range(config["hstop"]["max_probes"]):
        steps.append(k)
        path = checkpoints.hstop_step.get(case=name, k=k).output[0]
        if json.loads(Path(path).read_text())["status"] != "probing":
            break
    return steps


def hstop_last_step(wildcards):
    """The last step file of the chain (hstop_chain)."""
    name = hstop_run(wildcards).name
    return f"{RESULTS}/hstop/{name}/step~{hstop_chain(name)[-1]}.json"


def hstop_input(wildcards):
    """HSTOP_TARGET when the config has h_stop chains, nothing otherwise (the h_stop fits
    then report failure)."""
    return [HSTOP_TARGET] if HSTOP_RUNS else []


# ---- the h_stop chains' order and neighbours (hstop.smk) --------------------------------
from granflow.run.hstop_search import chain_order as hstop_chain_order


def hstop_same_bed(a, b):
    """Two chains on one bed: the same lambda and the same seed."""
    return a.case.lambda_over_d == b.case.lambda_over_d and a.seed == b.seed


def hstop_neighbours(wildcards):
    """With hstop.neighbours, the other chains on the run's bed (theta, Gamma and step
    directory of each); without, none: the plain bisection."""
    if not config["hstop"]["neighbours"]:
        return []
    me = hstop_run(wildcards)
    return [
        {"theta": r.case.theta, "gamma": r.case.gamma, "root": f"{RESULTS}/hstop/{r.name}"}
        for r in HSTOP_RUNS.values()
        if r.name != me.name and hstop_same_bed(r, me)
    ]


HSTOP_ORDER = hstop_chain_order([(r.case.theta, r.case.gamma) for r in HSTOP_RUNS.values()])
HSTOP_RANK = {list(HSTOP_RUNS)[i]: rank for rank, i in enumerate(HSTOP_ORDER)}


def hstop_priority(wildcards):
    """50 + how early the case's chain should run: above every scene (the chains are the
    run's long poles), the first chain of hstop_chain_order highest."""
    return 50 + len(HSTOP_RANK) - HSTOP_RANK[hstop_run(wildcards).name]
