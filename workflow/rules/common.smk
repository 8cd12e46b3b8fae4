# Config validation, wildcard constraints and the target lists: the one place that turns the
# config into jobs. Rules never rebuild this logic.
import os
import re
import sys
from pathlib import Path

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from granflow.studies import ablation as granflow_ablation
from granflow.model import config as granflow_config
from granflow.studies import convergence as granflow_convergence
from granflow.model import cost as granflow_cost
from granflow.model import sweep
from granflow.model.material import SceneError
from granflow.present import snapshots as granflow_snapshots

# YAML syntax, a top-level mapping, no key twice
for _configfile in workflow.configfiles:
    granflow_config.read_yaml(_configfile)
_resolved = granflow_config.resolve(config, Path(workflow.basedir) / "config" / "presets")
config.clear()
config.update(_resolved)
validate(config, "../schemas/config.schema.yaml")

POINTS = {p.name: p for p in sweep.points(config)}
for _name, _point in POINTS.items():  # refuse a bad scene before any simulation starts
    try:
        sweep.scene(config, _point)
    except SceneError as err:
        raise ValueError(f"scene {_name}: {err}") from None

SCENE = "theta~{theta}/N~{N}/gamma~{gamma}/dl~{dl}"


def total_cores():
    """--cores of a local run; a cluster executor may have none (then the estimate's 2)."""
    try:
        return int(workflow.cores)
    except Exception:
        return 2


def dry_run():
    """True for `snakemake -n` (the executor, which knows, is set only after parsing)."""
    import sys

    return any(
        a in ("--dry-run", "--dryrun") or re.fullmatch(r"-[a-zA-Z]*n[a-zA-Z]*", a)
        for a in sys.argv[1:]
    )


if dry_run():  # the cost of what is left, also before a dry run's job list
    print(granflow_cost.banner(config, cores=total_cores(), results="results"))


def default_profile_cores_under_slurm():
    """The refusal when a SLURM run inherits profiles/default's `cores` ('' when it does not).

    Snakemake loads profiles/default beside the Snakefile also next to `--profile
    profiles/slurm`, and its `cores: 2` then caps every job's threads (the h_stop chains' MPI
    ranks) at 2. A `--cores` on the command line or a `--workflow-profile` is the user's
    choice and passes.
    """
    plugin = getattr(workflow.executor_plugin, "name", None) or ""
    args = sys.argv[1:]
    chosen = any(
        a in ("--cores", "-c", "--workflow-profile")
        or a.startswith(("--cores=", "--workflow-profile="))
        or re.fullmatch(r"-c[0-9]+", a)
        for a in args
    )
    default = Path(workflow.basedir) / "profiles" / "default"
    if plugin != "slurm" or chosen or not (default.exists() or Path("profiles/default").exists()):
        return ""
    return (
        f"a SLURM run with {default}'s cores: {workflow.cores} would cap every job's "
        "threads (MPI ranks) at that: that profile is for local runs; run "
        "`snakemake --profile profiles/slurm --workflow-profile none ...`"
    )


onstart:
    if default_profile_cores_under_slurm():
        raise WorkflowError(default_profile_cores_under_slurm())
    print(granflow_cost.banner(config, cores=total_cores(), results="results"))


wildcard_constraints:  # what sweep.fmt writes for every accepted value (tests check it)
    theta=sweep.NUMBER_RE,
    N=r"[0-9]+",
    gamma=sweep.NUMBER_RE,
    dl=r"[0-9]+\.[0-9][0-9][0-9]",


def point(wildcards):
    name = SCENE.format(**{k: wildcards[k] for k in ("theta", "N", "gamma", "dl")})
    if name not in POINTS:
        raise ValueError(f"scene {name} is not in the configured grid")
    return POINTS[name]


def scene_params(wildcards):
    return sweep.scene_params(config, point(wildcards))


def scene_config_subset(wildcards):
    return sweep.scene_config_subset(config, point(wildcards).name)


def scene_threads(wildcards):
    return sweep.ranks(config, point(wildcards).n)


def on_slurm():
    """True under snakemake-executor-plugin-slurm: submitting, or inside a SLURM job (its
    job step runs an MPI job through a nested local Snakemake)."""
    plugin = getattr(workflow.executor_plugin, "name", None) or ""
    return plugin.startswith("slurm") or "SLURM_JOB_ID" in os.environ


def scene_mpi(wildcards):
    """The `mpi` resource of a simulate job: its MPI launcher, only for more than one rank.

    Under SLURM it is `srun` (the plugin then asks for `tasks` ranks, one CPU each); a
    one-rank job leaves it out (the plugin refuses `mpi` with tasks = 1). Locally it is
    `mpirun`, and the rank count is the job's threads, which Snakemake caps at --cores.
    The environment variable GRANFLOW_MPIRUN overrides the launcher in either case.
    """
    if scene_threads(wildcards) < 2:
        return None  # resource left out
    return "srun" if on_slurm() else "mpirun"


def scene_cpus_per_task(wildcards):
    """CPUs per SLURM task: 1 for an MPI job (one per rank), else the job's threads."""
    return 1 if scene_mpi(wildcards) else scene_threads(wildcards)


def benchmark_file(rule, job=None):
    """The one benchmark layout: results/benchmarks/<rule>/<job>.tsv, <job> being the job's
    wildcards (its scene, h_stop case and step, figure, ...) or, for a rule with one job, the
    rule's name. (benchmarks/ holds the tracked measurement scripts only.)"""
    return f"results/benchmarks/{rule}/{job or rule}.tsv"


def scene_files(pattern, points=None):
    """``pattern`` ('results/scenes/{scene}/...') for every point (or the given ones)."""
    points = POINTS.values() if points is None else points
    return [pattern.format(scene=p.name) for p in points]


def get_final_output():
    targets = scene_files("results/scenes/{scene}/profiles.nc")
    targets.append("results/sweep/sweep.nc")  # a documented output: redone when deleted
    if HSTOP_CASES:
        targets.append(HSTOP_TARGET)
    targets += ANALYSIS_TARGETS  # fits.csv, fits.nc, figures: defined in analysis.smk
    return targets


# ---- h_stop bisection chains --------------------------------------------------------------
HSTOP_CASES = {c.name: c for c in sweep.hstop_cases(config)}
HSTOP_CASE = "theta~{theta}/gamma~{gamma}/dl~{dl}"
HSTOP_TARGET = "results/hstop/hstop.nc"


wildcard_constraints:
    k=r"[0-9]+",


def hstop_case(wildcards):
    name = HSTOP_CASE.format(**{k: wildcards[k] for k in ("theta", "gamma", "dl")})
    if name not in HSTOP_CASES:
        raise ValueError(f"h_stop case {name} is not in the configured hstop grid")
    return HSTOP_CASES[name]


def hstop_range(wildcards):
    return sweep.hstop_range(config)


def hstop_scene_params(wildcards):
    """Physical parameters of the case's probes (N is set per probe)."""
    return sweep.hstop_scene_params(config, hstop_case(wildcards))


def hstop_threads(wildcards):
    return sweep.hstop_ranks(config)


def hstop_previous_step(wildcards):
    k = int(wildcards.k)
    if k == 0:
        return []
    return f"results/hstop/{hstop_case(wildcards).name}/step~{k - 1}.json"


def hstop_chain(case):
    """The steps of a case's bisection so far, [0, 1, ..., last]: one checkpoint get() per
    step, each on the step before (a step still to run stops the unrolling there)."""
    import json

    steps = []
    for k in range(config["hstop"]["max_probes"]):
        steps.append(k)
        path = checkpoints.hstop_step.get(**case.wildcards, k=k).output[0]
        if json.loads(Path(path).read_text())["status"] != "probing":
            break
    return steps


def hstop_last_step(wildcards):
    """The last step file of the case's chain (hstop_chain)."""
    case = hstop_case(wildcards)
    return f"results/hstop/{case.name}/step~{hstop_chain(case)[-1]}.json"


def hstop_files(pattern):
    return [pattern.format(case=c.name) for c in HSTOP_CASES.values()]


# ---- ablation (workflow/rules/ablation.smk) --------------------------------------------------
ABL_DIR = "results/ablation"
ABL_VARIANTS = {v.id: v for v in granflow_ablation.variants(config)}
ABL_POINTS = {
    v.id: {p.name: p for p in granflow_ablation.scene_points(config, v)}
    for v in ABL_VARIANTS.values()
}
ABL_CASES = {
    v.id: {c.name: c for c in granflow_ablation.hstop_cases(config, v)}
    for v in ABL_VARIANTS.values()
}
ABL_OUTPUTS = [f"{ABL_DIR}/ablation.csv", f"{ABL_DIR}/ablation.png"]


wildcard_constraints:
    variant="|".join(re.escape(v) for v in ABL_VARIANTS if v != "default"),


def ablation_files(vid):
    """Profiles and h_stop summaries of one variant (the default sweep's for "default")."""
    root = "results" if vid == "default" else f"{ABL_DIR}/{vid}"
    return {
        "profiles": [f"{root}/scenes/{name}/profiles.nc" for name in ABL_POINTS[vid]],
        "hstop": [f"{root}/hstop/{name}/hstop.json" for name in ABL_CASES[vid]],
    }


def ablation_point(wildcards):
    name = SCENE.format(**{k: wildcards[k] for k in ("theta", "N", "gamma", "dl")})
    return ABL_POINTS[wildcards.variant][name]


def ablation_case(wildcards):
    name = HSTOP_CASE.format(**{k: wildcards[k] for k in ("theta", "gamma", "dl")})
    return ABL_CASES[wildcards.variant][name]


def ablation_config(wildcards):
    return granflow_ablation.variant_config(config, ABL_VARIANTS[wildcards.variant])


# ---- analysis targets (workflow/rules/analysis.smk) ------------------------------------------
#: the scene of Fig. 2 (workflow/rules/snapshots.smk): the one nearest the paper's
FIG02_SCENE = granflow_snapshots.fig02_scene(
    [(p.name, p.n_paper, p.gamma) for p in POINTS.values()]
)
GRAVITY_FIGURES = ["fig03", "fig04", "fig05", "fig06", "fig07"]
VIBRATION_FIGURES = ["fig08", "fig09", "fig10", "fig11", "fig12", "fig13"]
ANALYSIS_TARGETS = ["results/tables/fits.csv", "results/fits/fits.nc"] + expand(
    "results/figures/{fig}.{ext}", fig=GRAVITY_FIGURES + VIBRATION_FIGURES, ext=["png", "pdf"]
)


def hstop_input(wildcards):
    """HSTOP_TARGET (results/hstop/hstop.nc) when common.smk defines it and the config has
    h_stop cases; nothing otherwise (the h_stop fits then report failure)."""
    target = globals().get("HSTOP_TARGET")
    cases = globals().get("HSTOP_CASES", True)
    return [target] if target and cases else []


def report_benchmarks(wildcards):
    """The benchmark files of every job whose results the report shows (the jobs of `all`
    and fig02): the inputs of its cost table."""
    files = scene_files(benchmark_file("simulate", "{scene}"))
    files += scene_files(benchmark_file("reduce_profiles", "{scene}"))
    files += [benchmark_file("collect_sweep"), benchmark_file("fit_laws")]
    files += [benchmark_file("plot_gravity_figure", fig) for fig in GRAVITY_FIGURES]
    files += [benchmark_file("plot_vibration_figure", fig) for fig in VIBRATION_FIGURES]
    if HSTOP_CASES:
        for case in HSTOP_CASES.values():
            files += [
                benchmark_file("hstop_step", f"{case.name}/step~{k}") for k in hstop_chain(case)
            ]
            files.append(benchmark_file("hstop_summary", case.name))
        files.append(benchmark_file("collect_hstop"))
    if FIG02_SCENE:
        files.append(benchmark_file("fig02"))
    return files


def sweep_points():
    """The config's grid points as plain data (row, regime, Table 2 N) for collect_sweep."""
    return {
        name: {
            "row": p.row,
            "regime": p.regime,
            "theta": p.theta,
            "n_paper": p.n_paper,
            "n": p.n,
            "gamma": p.gamma,
            "lambda_over_d": p.lambda_over_d,
        }
        for name, p in POINTS.items()
    }


# ---- convergence study (workflow/rules/convergence.smk) --------------------------------------
CONV_JOBS = {j.name: j for j in granflow_convergence.jobs(config)}
CONV_DIR = "results/convergence"
CONV_OUTPUTS = [
    f"{CONV_DIR}/convergence.csv",
    f"{CONV_DIR}/convergence.nc",
    f"{CONV_DIR}/error_vs_cost.png",
]


def convergence_config():
    """The config sections the convergence study reads: a scene's (sweep.SCENE_CONFIG_KEYS),
    h_stop's and its own. Not the grid: a new grid row reruns no convergence job."""
    keys = (*sweep.SCENE_CONFIG_KEYS, "hstop", "convergence")
    return {k: config[k] for k in keys if k in config}


def convergence_job_input(wildcards):
    """A short run starts from the default gravity run's last restart."""
    if CONV_JOBS[wildcards.cjob].kind == "short":
        default = granflow_convergence.default_job(config, "gravity").name
        return {"default": f"{CONV_DIR}/jobs/{default}/rows.json"}
    return {}
