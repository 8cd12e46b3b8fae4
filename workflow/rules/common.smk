# The config turned into jobs: validated once, the study's directories, the wildcard
# constraints and the target lists. Policy (how a job is launched, what a run costs, what
# went wrong) lives in the package; rules never rebuild this logic.
import re
import sys
from pathlib import Path

from snakemake.exceptions import WorkflowError

from granflow.engine import launch
from granflow.model import config as granflow_config
from granflow.model import cost as granflow_cost
from granflow.model import sweep
from granflow.model.material import SceneError
from granflow.present import progress as granflow_progress
from granflow.present import snapshots as granflow_snapshots

PRESETS = Path(workflow.basedir) / "config" / "presets"
for _configfile in workflow.configfiles:  # YAML syntax, a mapping, no key twice
    try:
        granflow_config.read_yaml(_configfile)
    except UnicodeDecodeError:
        raise WorkflowError(
            f"--configfile {_configfile}: not a YAML file. --configfile takes every "
            "argument after it: give targets first (snakemake TARGET --configfile FILE) "
            "or after `--`"
        ) from None
_resolved = granflow_config.resolve(config, PRESETS)  # validated, defaults filled in
config.clear()
config.update(_resolved)
#: the shipped reproduction: runs whose inputs equal its runs' keep untagged names
REFERENCE = granflow_config.load(PRESETS.parent / "config.yaml", PRESETS)
RESULTS, LOGS = sweep.study_root(config)

RUNS = {r.name: r for r in sweep.scene_runs(config, REFERENCE)}
for _run in RUNS.values():  # refuse a bad scene before any simulation starts
    try:
        sweep.scene(config, _run.point, seed=_run.seed)
    except SceneError as err:
        raise ValueError(f"scene {_run.name}: {err}") from None
HSTOP_RUNS = {r.name: r for r in sweep.hstop_runs(config, REFERENCE)}
HSTOP_CASES = HSTOP_RUNS  # every h_stop chain, by its directory name
HSTOP_TARGET = f"{RESULTS}/hstop/hstop.nc"
SCENE = "{scene}"  # a scene run's directory under RESULTS/scenes/
HSTOP_CASE = "{case}"  # an h_stop chain's directory under RESULTS/hstop/
_TAG_SEED = r"(?:/p~[0-9a-f]{8})?/seed~[0-9]+"
_N = sweep.NUMBER_RE


wildcard_constraints:  # what sweep.fmt and the run names write (tests check it)
    scene=rf"theta~{_N}/N~[0-9]+/gamma~{_N}/dl~[0-9]+\.[0-9]{{3}}{_TAG_SEED}",
    case=rf"theta~{_N}/gamma~{_N}/dl~[0-9]+\.[0-9]{{3}}{_TAG_SEED}",
    theta=_N,
    N=r"[0-9]+",
    gamma=_N,
    dl=r"[0-9]+\.[0-9][0-9][0-9]",
    k=r"[0-9]+",


def total_cores():
    """--cores of a local run; a cluster executor may have none (then the estimate's 2)."""
    try:
        return int(workflow.cores)
    except Exception:
        return 2


# the cost of what is left to run, before the plan (a run's names carry its inputs, so a
# run is left exactly when its output is missing)
print(
    granflow_cost.banner(
        config, cores=total_cores(), results=RESULTS, runs=(RUNS, HSTOP_RUNS)
    ),
    file=sys.stderr,
)


onstart:
    _refusal = launch.default_profile_refusal(
        sys.argv[1:],
        getattr(workflow.executor_plugin, "name", None),
        workflow.cores,
        workflow.basedir,
    )
    if _refusal:
        raise WorkflowError(_refusal)
    granflow_progress.start_clock(workflow, config, RESULTS, (RUNS, HSTOP_RUNS))


def scene_run(wildcards):
    if wildcards.scene not in RUNS:
        raise ValueError(f"scene {wildcards.scene} is not in the configured grid")
    return RUNS[wildcards.scene]


def scene_params(wildcards):
    r = scene_run(wildcards)
    return sweep.Digest(sweep.scene_params({**config, "seed": r.seed}, r.point))


def scene_config_subset(wildcards):
    r = scene_run(wildcards)
    subset = sweep.scene_config_subset(config, r.point.name)
    return sweep.Digest({**subset, "seed": r.seed, "run": r.name})


def scene_threads(wildcards):
    return sweep.ranks(config, scene_run(wildcards).point.n)


def scene_mpi(wildcards):
    """The `mpi` resource of a simulate job (granflow.engine.launch.mpi_launcher)."""
    return launch.mpi_launcher(scene_threads(wildcards), workflow.executor_plugin.name)


def scene_cpus_per_task(wildcards):
    return launch.cpus_per_task(scene_threads(wildcards), workflow.executor_plugin.name)


def benchmark_file(rule, job=None):
    """The one benchmark layout: RESULTS/benchmarks/<rule>/<job>.tsv, <job> being the job's
    wildcards (its scene, h_stop case and step, figure, ...) or, for a rule with one job,
    the rule's name. (benchmarks/ holds the tracked measurement scripts only.)"""
    return f"{RESULTS}/benchmarks/{rule}/{job or rule}.tsv"


def scene_files(pattern, runs=None):
    """``pattern`` ('.../scenes/{scene}/...') for every scene run (or the given ones)."""
    runs = RUNS.values() if runs is None else runs
    return [pattern.format(scene=r.name) for r in runs]


def hstop_files(pattern):
    return [pattern.format(case=name) for name in HSTOP_RUNS]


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
    return sweep.Digest(sweep.hstop_scene_params({**config, "seed": r.seed}, r.case))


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


# ---- the sweep's targets: scenes, h_stop, fits, figures, Fig. 2 and the report's index -----
#: the scene of Fig. 2 (workflow/rules/snapshots.smk): the first seed's nearest the paper's
FIG02_SCENE = granflow_snapshots.fig02_scene(
    [(r.name, r.point.n_paper, r.point.gamma) for r in RUNS.values()]
)
GRAVITY_FIGURES = ["fig03", "fig04", "fig05", "fig06", "fig07"]
VIBRATION_FIGURES = ["fig08", "fig09", "fig10", "fig11", "fig12", "fig13"]
ANALYSIS_TARGETS = [f"{RESULTS}/tables/fits.csv", f"{RESULTS}/fits/fits.nc"] + expand(
    f"{RESULTS}/figures/{{fig}}.{{ext}}",
    fig=GRAVITY_FIGURES + VIBRATION_FIGURES,
    ext=["png", "pdf"],
)
FIG02_TARGETS = [f"{RESULTS}/figures/fig02.png"] if FIG02_SCENE else []
REPORT_INDEX = f"{RESULTS}/report/index.html"


def get_final_output():
    targets = scene_files(f"{RESULTS}/scenes/{{scene}}/profiles.nc")
    if HSTOP_RUNS:
        targets.append(HSTOP_TARGET)
    return targets + ANALYSIS_TARGETS + FIG02_TARGETS + [REPORT_INDEX]


def sweep_points():
    """What collect_sweep cannot read from a scene's file: its row, regime, Table 2 N and
    seed (theta, N, Gamma and d/lambda come from the file's attributes only)."""
    return sweep.Digest(
        {
            name: {
                "row": r.point.row,
                "regime": r.point.regime,
                "n_paper": r.point.n_paper,
                "seed": r.seed,
            }
            for name, r in RUNS.items()
        }
    )
