"""The price of the jobs Snakemake plans for the targets asked, job by job.

Snakemake's plan (the jobs its DAG will run, :func:`planned_jobs`) names each job's rule
and wildcards; :func:`price_plan` prices every job from the cost model
(:mod:`granflow.model.cost`) under its two bounds and the expected value between them
(:data:`BOUNDS`), in core-seconds on the job's ranks:

* ``simulate``, ``reduce_profiles``: the scene run's (:func:`granflow.model.cost.estimate`),
  expected by the rule's fraction (:data:`granflow.model.cost.BETWEEN_BOUNDS`);
* ``hstop_step``: a checkpoint, so the plan shows each chain's next step only; that job
  carries the rest of its chain from that step on (:func:`granflow.model.cost.remaining`);
* ``phase_chain``: the chain's probes (:func:`granflow.model.cost.phase_chain_cost`),
  expected by the phase chains' own measured fraction;
* ``ladder_study``: a nested Snakemake run of the rung's own config for one seed
  (:func:`granflow.studies.ladder.study_command`): the scenes and chains left in its own
  results folder, the fixed jobs of its targets and a Snakemake start, on its 2 threads;
* ``ablation_scene``, ``ablation_hstop``: a scene run (simulated and reduced in one job) or a
  whole h_stop chain of the variant's config (:func:`granflow.studies.ablation.variant_config`);
* ``convergence_job``: its fixed-length run (settle, tilt, transient and averaging time, and
  the default run's extra reductions) within the measured spread of a run's price
  (:data:`granflow.model.cost.RUN_RATIO_BAND`), its bisection, or its collisions;
* any other rule with outputs: between the fastest and slowest measured job of its rule,
  expected at its mean in the default run (:data:`granflow.model.cost.FIXED_JOB_RANGE_S`,
  :data:`granflow.model.cost.FIXED_JOB_S`); a rule without outputs (``all``, ``ladder``) is
  a target only and costs nothing.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from granflow.model import config as gconfig
from granflow.model import cost, phase, sweep
from granflow.studies import ablation, convergence, ladder

#: the columns of a price: the model's lower bound, the expected value, its upper bound
BOUNDS = ("lower", "expected", "upper")
#: the threads a nested ladder study runs on (workflow/rules/ladder.smk)
LADDER_THREADS = 2


@dataclass(frozen=True)
class PlannedJob:
    """One job of Snakemake's plan: its rule, wildcards and files."""

    rule: str
    wildcards: Mapping[str, str] = field(default_factory=dict)
    outputs: tuple[str, ...] = ()
    logs: tuple[str, ...] = ()
    benchmark: str = ""


@dataclass(frozen=True)
class Study:
    """What the price reads from the workflow: the validated config, its scene runs and
    h_stop chains by name, its results folder, its config files (a ladder rung's nested
    study reads them), the reference config runs are named against, the presets."""

    config: Mapping[str, Any]
    runs: Mapping[str, sweep.SceneRun]
    hstop_runs: Mapping[str, sweep.HStopRun]
    results: str = "results"
    configfiles: Sequence[str] = ()
    reference: Mapping[str, Any] | None = None
    presets: str | None = None


@dataclass(frozen=True)
class Priced:
    """A planned job with its price: core-seconds per bound on ``ranks`` cores. ``unit``
    names the run it advances (a chain's steps share their chain's), empty for a target."""

    job: PlannedJob
    unit: str
    ranks: int
    core_s: Mapping[str, float]
    #: why the model could not price the job (then priced as a job without LIGGGHTS)
    unpriced: str = ""

    def wall(self, bound: str) -> float:
        return self.core_s[bound] / max(1, self.ranks)


def planned_jobs(dag: Any) -> list[PlannedJob]:
    """The jobs a Snakemake DAG will run (``dag.needrun_jobs()``), as plain data."""
    out = []
    for job in dag.needrun_jobs():
        bench = job.benchmark
        out.append(PlannedJob(job.rule.name, dict(job.wildcards_dict),
                              tuple(str(f) for f in job.output),
                              tuple(str(f) for f in job.log), str(bench) if bench else ""))
    return out


def _between(lower: float, upper: float, rule: str) -> dict[str, float]:
    f = cost.BETWEEN_BOUNDS.get(rule, 0.0)
    return {"lower": lower, "expected": lower + f * (upper - lower), "upper": upper}


def _same(seconds: float) -> dict[str, float]:
    return dict.fromkeys(BOUNDS, seconds)


def _fixed(rule: str) -> dict[str, float]:
    """A job without LIGGGHTS: its rule's fastest and slowest measured job, expected at
    its mean in the default run."""
    lo, up = cost.fixed_range(rule)
    return {"lower": lo, "expected": cost.fixed_seconds(rule), "upper": up}


def _banded(seconds: float) -> dict[str, float]:
    """A LIGGGHTS run of fixed length: its price within the measured spread of the
    calibration's jobs (:data:`granflow.model.cost.RUN_RATIO_BAND`)."""
    lo, up = cost.RUN_RATIO_BAND
    return {"lower": lo * seconds, "expected": seconds, "upper": up * seconds}


def _chain_probes(est: cost.Estimate, chain: str) -> list[float]:
    """Core-seconds of each probe of one chain of an estimate, in step order."""
    per_job = est.rules.get("hstop_step", cost.RuleCost("")).per_job
    probes = [(int(job.rsplit("~", 1)[1]), s) for job, s in per_job.items()
              if cost.chain_of(job) == chain]
    return [s for _, s in sorted(probes)]


class _Pricer:
    """Prices the jobs of one plan; the estimates of its runs are made once."""

    def __init__(self, study: Study, jobs: list[PlannedJob]) -> None:
        self.study, self.config = study, study.config
        scenes = {j.wildcards.get("scene") for j in jobs
                  if j.rule in ("simulate", "reduce_profiles")}
        chains = {j.wildcards.get("case") for j in jobs if j.rule == "hstop_step"}
        runs = ({n: study.runs[n] for n in scenes if n in study.runs},
                {c: study.hstop_runs[c] for c in chains if c in study.hstop_runs})
        self.main = {b: cost.estimate(self.config, b, runs=runs) for b in cost.BOUNDS}

    def price(self, job: PlannedJob) -> Priced:
        wc, rule = job.wildcards, job.rule
        if rule in ("simulate", "reduce_profiles"):
            name = wc["scene"]
            lo, up = (self.main[b].rules[rule].per_job[name] for b in ("lower", "upper"))
            ranks = sweep.ranks(self.config, self.study.runs[name].point.n) \
                if rule == "simulate" else 1
            return Priced(job, f"scene:{name}" if rule == "simulate" else f"{rule}:{name}",
                          ranks, _between(lo, up, rule))
        if rule == "hstop_step":
            k, chain = int(wc["k"]), wc["case"]
            lo, up = (cost.remaining(_chain_probes(self.main[b], chain), k)
                      for b in ("lower", "upper"))
            return Priced(job, f"chain:{chain}", sweep.hstop_ranks(self.config),
                          _between(lo, up, rule))
        if rule == "phase_chain":
            ch = phase.chain_from_wildcards(self.config, wc)
            (_, lo, ranks), (_, up, _) = (cost.phase_chain_cost(self.config, ch, b)
                                          for b in ("lower", "upper"))
            return Priced(job, f"phase:{ch.name}", ranks,
                          _between(lo * ranks, up * ranks, "phase_chain"))
        if rule == "ladder_study":
            return self._ladder(job)
        if rule in ("ablation_scene", "ablation_hstop"):
            return self._ablation(job)
        if rule == "convergence_job":
            return self._convergence(job)
        if not job.outputs:
            return Priced(job, "", 1, _same(0.0))
        return Priced(job, f"{rule}:{_label(wc)}", 1, _fixed(rule))

    def _ladder(self, job: PlannedJob) -> Priced:
        """One (rung, seed): its nested study's wall on its threads, held for that long."""
        rung, seed = ladder.rung(job.wildcards["rung"]), int(job.wildcards["seed"])
        user: dict[str, Any] = {}
        for f in self.study.configfiles:
            user = gconfig.deep_merge(user, gconfig.read_yaml(f))
        presets = self.study.presets or gconfig.project_presets()
        cfg = sweep.for_seed(gconfig.resolve({**user, "fidelity": rung.name}, presets), seed)
        workdir = ladder.study_dir(f"{self.study.results}/ladder", rung.name, seed)
        ref = self.study.reference
        runs = ({} if rung.parts == "hstop" else
                {r.name: r for r in sweep.scene_runs(cfg, ref)},
                {r.name: r for r in sweep.hstop_runs(cfg, ref)})
        results = Path(workdir) / sweep.study_root(cfg)[0]
        lo, up = (cost.estimate(cfg, b, results=results, runs=runs) for b in ("lower", "upper"))
        nested = {"lower": lo, "expected": cost.expected(lo, up), "upper": up}
        tail = ["collect_hstop"] if rung.parts == "hstop" else ["collect_sweep", "fit_laws"]
        fixed = cost.SNAKEMAKE_START_S + cost.fixed_seconds("ladder_study") + sum(
            cost.fixed_seconds(r) for r in tail)
        core = {b: LADDER_THREADS * (e.wall_seconds(LADDER_THREADS) + fixed)
                for b, e in nested.items()}
        return Priced(job, f"ladder:{rung.name}/seed~{seed}", LADDER_THREADS, core)

    def _ablation(self, job: PlannedJob) -> Priced:
        """A variant's scene (simulated and reduced in its job) or whole h_stop chain."""
        wc = job.wildcards
        variant = {v.id: v for v in ablation.variants(self.config)}[wc["variant"]]
        vcfg = ablation.variant_config(self.config, variant)
        seed = sweep.seeds(vcfg)[0]
        if job.rule == "ablation_scene":
            point = {p.name: p for p in ablation.scene_points(self.config, variant)}[
                _label(wc, ("theta", "N", "gamma", "dl"))]
            run = sweep.SceneRun(point, seed)
            est = {b: cost.estimate(vcfg, b, runs=({run.name: run}, {})) for b in cost.BOUNDS}
            lo, up = (sum(est[b].rules[r].per_job[run.name]
                          for r in ("simulate", "reduce_profiles")) for b in ("lower", "upper"))
            return Priced(job, f"ablation:{wc['variant']}/{point.name}",
                          sweep.ranks(vcfg, point.n), _between(lo, up, "simulate"))
        case = {c.name: c for c in ablation.hstop_cases(self.config, variant)}[
            _label(wc, ("theta", "gamma", "dl"))]
        chain = sweep.HStopRun(case, seed)
        lo, up = (sum(_chain_probes(cost.estimate(vcfg, b, runs=({}, {chain.name: chain})),
                                    chain.name)) for b in ("lower", "upper"))
        return Priced(job, f"ablation:{wc['variant']}/{case.name}", sweep.hstop_ranks(vcfg),
                      _between(lo, up, "hstop_step"))

    def _convergence(self, job: PlannedJob) -> Priced:
        cjob = {j.name: j for j in convergence.jobs(self.config)}[job.wildcards["cjob"]]
        unit = f"convergence:{cjob.name}"
        c = self.config["convergence"]
        if cjob.kind == "restitution":  # a LIGGGHTS run of two beads per dt
            starts = len(c["restitution_dt"])
            return Priced(job, unit, 1, _banded(cost.run_wall(0.0, 1, starts)))
        if cjob.kind == "hstop":  # one bisection at the job's dt
            cfg = convergence.study_config(self.config, cjob.dt, cjob.base_over_d)
            cfg["hstop"] = {**cfg["hstop"], "protocol": "bisection"}
            case = sweep.HStopCase(theta=float(c["hstop"]["theta"]),
                                   gamma=float(c["hstop"]["gamma"]),
                                   lambda_over_d=float(c["lambda_over_d"]))
            chain = sweep.HStopRun(case, sweep.seeds(cfg)[0])
            lo, up = (sum(_chain_probes(cost.estimate(cfg, b, runs=({}, {chain.name: chain})),
                                        chain.name)) for b in ("lower", "upper"))
            return Priced(job, unit, 1, _between(lo, up, "hstop_step"))
        return Priced(job, unit, 1, _banded(convergence_run_seconds(self.config, cjob)))


def convergence_run_seconds(config: Mapping[str, Any], cjob: convergence.Job) -> float:
    """Wall seconds (one rank) of a gravity, vibration or short convergence job: a fixed
    protocol (no steady test). A short job flows one segment from the default gravity run's
    restart; the default runs reduce their dumps again, in the same job, for every averaging
    window and bin width of the study."""
    c = config["convergence"]
    scene = convergence.job_scene(config, cjob)
    seg_steps = scene.steps(scene.timing.segment_time)
    if cjob.kind == "short":  # the controller is asked after a segment: one, then one averaged
        prep, average, n_seg = 0, 1, 2
    else:
        prep = scene.preparation_steps()
        average = cost.segments_for(c["timing"]["average_time"], scene)
        n_seg = cost.segments_for(c["timing"]["transient_time"], scene) + average
    ps = float(scene.n_particles) * (prep + n_seg * seg_steps)
    wall = cost.run_wall(ps, 1, n_seg + (1 if prep else 0), dt=scene.dt)
    reductions = 1
    if cjob == convergence.default_job(config, cjob.kind):
        reductions += len(c["average_times"]) + len(c["bins_over_d"])
    return wall + reductions * cost.reduce_rows(scene, average) / cost.REDUCE_ROWS_PER_S


def _label(wildcards: Mapping[str, str], keys: Iterable[str] | None = None) -> str:
    """``k~v/...`` of the wildcards (all, or ``keys`` in that order)."""
    keys = list(wildcards) if keys is None else list(keys)
    return "/".join(f"{k}~{wildcards[k]}" for k in keys)


def price_plan(jobs: list[PlannedJob], study: Study) -> list[Priced]:
    """Every planned job with its price (module docstring). A job the model cannot price
    (its run unknown to the study) is priced as a job without LIGGGHTS and says why."""
    pricer = _Pricer(study, jobs)
    out = []
    for job in jobs:
        try:
            out.append(pricer.price(job))
        except (KeyError, ValueError, TypeError) as err:
            out.append(Priced(job, f"{job.rule}:{_label(job.wildcards)}", 1,
                              _same(cost.fixed_seconds(job.rule)),
                              f"{type(err).__name__}: {err}"))
    return out


@dataclass(frozen=True)
class Totals:
    """A plan's core-seconds and wall seconds on ``cores`` per bound."""

    core_s: Mapping[str, float]
    wall_s: Mapping[str, float]
    cores: int


def totals(priced: list[Priced], cores: int) -> Totals:
    """Core-seconds and wall time per bound: the jobs packed on ``cores`` cores, but never
    less than the longest job (a chain, a nested study) followed by the plan's one-job
    rules (collect, fit, report: they wait for the rest)."""
    counts: dict[str, int] = {}
    for p in priced:
        counts[p.job.rule] = counts.get(p.job.rule, 0) + 1
    core, wall = {}, {}
    for b in BOUNDS:
        core[b] = sum(p.core_s[b] for p in priced)
        tail = sum(p.wall(b) for p in priced
                   if counts[p.job.rule] == 1 and p.job.rule in cost.FIXED_JOB_S)
        longest = max((p.wall(b) for p in priced), default=0.0)
        wall[b] = max(core[b] / max(1, cores), longest + tail)
    return Totals(core, wall, cores)
