# The config turned into jobs: validated once, the study's directories, the wildcard
# constraints and the target lists. Policy (how a job is launched, what a run costs, what
# went wrong) lives in the package; rules never rebuild this logic.
import re
import sys
from pathlib import Path

from snakemake.exceptions import WorkflowError

from granflow.engine import launch
from granflow.model import config as granflow_config
from granflow.model import phase as granflow_phase
from granflow.model import sweep
from granflow.present import banner as granflow_banner
from granflow.present import plan_price as granflow_plan
from granflow.present import progress as granflow_progress
from granflow.present import report as granflow_report
from granflow.present.figures import particles as granflow_particles
from granflow.present.figures import registry as granflow_registry
from granflow.run import heal as granflow_heal
from granflow.run import interrupt as granflow_interrupt

PRESETS = Path(workflow.basedir) / "config" / "presets"
for _configfile in workflow.configfiles:  # YAML syntax, a mapping, no key twice
    granflow_config.read_yaml(_configfile)
_resolved = granflow_config.resolve(config, PRESETS)  # validated, defaults filled in
config.clear()
config.update(_resolved)
#: the shipped reproduction: runs whose inputs equal its runs' keep untagged names
REFERENCE = granflow_config.load(PRESETS.parent / "config.yaml", PRESETS)
RESULTS, LOGS = sweep.study_root(config)

sweep.check_scenes(config)  # refuse a bad scene or chain before any simulation starts
RUNS = {r.name: r for r in sweep.scene_runs(config, REFERENCE)}
HSTOP_RUNS = {r.name: r for r in sweep.hstop_runs(config, REFERENCE)}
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


def given_cores():
    """--cores, or None where an executor plugin runs without (workflow.cores raises)."""
    try:
        return int(workflow.cores)
    except Exception:
        return None


def total_cores():
    """--cores of a local run; a cluster executor may have none (then the estimate's 2)."""
    return given_cores() or 2


# every file of the study verified before the plan (granflow.run.heal): a damaged one is
# moved aside and so rebuilt by this run (-n names it; --touch, --lint check nothing)
HEALED = []
if workflow.is_main_process and granflow_heal.checks_files(sys.argv[1:]):
    HEALED = granflow_heal.heal(
        granflow_heal.study_files(
            RESULTS, RUNS, HSTOP_RUNS, [c.name for c in granflow_phase.chains(config)]
        ),
        f"{LOGS}/heal",
        move=not workflow.output_settings.dryrun,
    )


# the price of the jobs Snakemake plans for the targets asked, printed once the plan is made
# (a dry run too; granflow.present.banner); not again in each job of a cluster run
PRICED = granflow_plan.Study(config, RUNS, HSTOP_RUNS, RESULTS, workflow.configfiles, REFERENCE)
if not (workflow.remote_exec or workflow.subprocess_exec):
    granflow_banner.install(workflow, PRICED, total_cores)


onstart:
    _refusal = launch.default_profile_refusal(
        sys.argv[1:],
        getattr(workflow.executor_plugin, "name", None),
        given_cores(),
        workflow.basedir,
    )
    if _refusal:
        raise WorkflowError(_refusal)
    granflow_progress.start_clock(workflow, PRICED, total_cores)
    granflow_interrupt.watch()  # Ctrl-C and SIGTERM: onerror says the run was interrupted


def print_summary():
    """The headline's laws; the unsteady, undecided, failed and rebuilt, each with its file."""
    laws = granflow_report.headline_summary(f"{RESULTS}/tables/fits.csv")
    problems = granflow_report.run_problems(RESULTS, LOGS, list(RUNS), list(HSTOP_RUNS))
    problems += [granflow_report.healed_problem(h) for h in HEALED]
    print("\n".join(filter(None, [laws, granflow_report.summary_text(problems)])), file=sys.stderr)


onsuccess:
    print_summary()


onerror:
    print_summary()
    granflow_interrupt.end_if_interrupted(log)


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


# ---- the sweep's targets: scenes, h_stop, fits, figures, Fig. 2 and the report's index -----
#: the scene of Fig. 2 (workflow/rules/snapshots.smk): the first seed's nearest the paper's
FIG02_SCENE = granflow_particles.fig02_scene(
    [(r.name, r.point.n_paper, r.point.gamma) for r in RUNS.values()]
)
#: the paper's figures the study's grid feeds: an own sweep draws only those
FED_FIGURES = granflow_registry.figures_fed_by(
    *granflow_registry.grid_datasets(
        [r.point for r in RUNS.values()], [r.case for r in HSTOP_RUNS.values()]
    )
)
GRAVITY_FIGURES = [f"fig0{k}" for k in range(3, 8) if f"fig0{k}" in FED_FIGURES]
VIBRATION_FIGURES = [f"fig{k:02d}" for k in range(8, 14) if f"fig{k:02d}" in FED_FIGURES]
ANALYSIS_TARGETS = [f"{RESULTS}/tables/fits.csv", f"{RESULTS}/fits/fits.nc"] + expand(
    f"{RESULTS}/figures/{{fig}}.{{ext}}",
    fig=GRAVITY_FIGURES + VIBRATION_FIGURES,
    ext=["png", "pdf"],
)
FIG02_TARGETS = (
    expand(f"{RESULTS}/figures/fig02.{{ext}}", ext=["png", "pdf"]) if FIG02_SCENE else []
)
REPORT_INDEX = f"{RESULTS}/report/index.html"
#: the README's headline as this run makes it (report.smk), thumbnails of the figures fed
HEADLINE_FIGURES = [f for f in granflow_report.HEADLINE_FIGURES if f in FED_FIGURES]
HEADLINE_MD = f"{RESULTS}/report/headline.md"
DEFAULT_SEEDS = sweep.seeds(REFERENCE)  # the reproduction's (a headline names others)
# every page and thumbnail a target, so that a deleted or damaged one is written again
REPORT_PAGES = [REPORT_INDEX] + [f"{RESULTS}/report/{p}.html" for p in ("fits", "runs", "cost")]
REPORT_PAGES += [HEADLINE_MD] + [f"{RESULTS}/report/{f}.png" for f in HEADLINE_FIGURES]


def run_records():
    """Every scene run's manifest and chain summary: targets, so that a deleted or moved one
    is redone (Snakemake rebuilds a missing file no target names only when its users rerun)."""
    return scene_files(f"{RESULTS}/scenes/{{scene}}/run/manifest.json") + hstop_files(
        f"{RESULTS}/hstop/{{case}}/hstop.json"
    )


def get_final_output():
    targets = run_records() + scene_files(f"{RESULTS}/scenes/{{scene}}/profiles.nc")
    targets.append(f"{RESULTS}/sweep/sweep.nc")  # a documented output: redone when deleted
    if HSTOP_RUNS:
        targets.append(HSTOP_TARGET)
    return targets + ANALYSIS_TARGETS + FIG02_TARGETS + REPORT_PAGES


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
