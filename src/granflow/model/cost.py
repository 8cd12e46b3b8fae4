"""Predicted cost of a config: core-seconds per rule and in total, from particle-steps.

The model counts flowing particle-steps (the bed's spheres are not integrated and a 10d x 10d
base holds only a few of them) and divides by a measured throughput. Everything it assumes is
here, named:

* **simulate** (one job per scene): settle + tilt (whole vibration periods, as
  :meth:`granflow.model.scene.Scene.steps` rounds them) and the flow. The flow time is bounded:

  - ``upper`` (the default): every run goes to ``timing.max_time`` and is then averaged for
    ``timing.average_time`` (a run found steady at the limit is still averaged, so this is
    the longest a run can take);
  - ``lower``: every run is steady (or arrested) as early as the steady test can say so,
    after two ``steady.window`` (rounded up to whole segments), then averaged.

  Arrested scenes (v20ctl, thin piles) and early-steady ones stop well before the upper
  bound; a real sweep lies between the two.
* **hstop_step** (one job per probe): the bisection of :mod:`granflow.run.hstop` probes
  ``n_max``, ``n_min``, then ``k = ceil(log2((h_max - h_min) / (2 tol)))`` midpoints, at most
  ``max_probes`` in all. The first probe also settles and tilts ``n_max`` beads; every probe
  runs at most ``probe_time`` (``upper``) or two ``hstop.window`` (``lower``: decided at the
  first chance). A chain whose h_stop lies outside [h_min, h_max] ends after one or two
  probes: neither bound covers that, both overestimate it. The probes' N: n_max, n_min, and the midpoints at about (n_min + n_max) / 2,
  so the mean N is about half of n_max.
* **reduce_profiles**: a fixed cost per job and the atom and contact rows read from the
  averaging segments at a measured row rate (:func:`reduce_wall`); **hstop_summary**,
  **collect_hstop**: a fixed job overhead. The price of the jobs
  Snakemake plans for a target (:mod:`granflow.present.plan_price`) counts every job that
  runs no LIGGGHTS (fits, figures, reports) at its measured seconds, :data:`FIXED_JOB_S`.

Disk (:class:`Disk`): the bytes a run leaves and the most it holds at once. A scene writes
a binary atom dump (``ATOM_BYTES`` per bead and snapshot) and a text contact dump
(``CONTACT_BYTES`` per bead and contact snapshot) for every segment; when it is done
(:func:`granflow.run.rundir.prune_dumps`) only its averaging segments keep their dumps, beside
its last restart (``RESTART_BYTES`` per atom). An h_stop probe keeps its last restart and
one snapshot. ``peak`` is one run's dumps and two restarts before the pruning (the upper
bound of its segments).

Core-seconds of a job on r MPI ranks = r x wall seconds, with the wall seconds =
particle-steps x step_factor(dt) / (throughput_1 x speedup(r)); ``speedup(2)`` is measured,
more ranks are extrapolated at the same parallel efficiency. ``throughput_1`` is measured at
the presets' time step :data:`DT_REF_S`; a smaller step costs less per step
(:func:`step_factor`: the neighbour lists are rebuilt per simulated time, not per step).
Each LIGGGHTS start (settle, every segment) adds ``LIGGGHTS_START_S`` and each Snakemake job
``JOB_OVERHEAD_S`` of wall time.

Ranges: a job that runs no LIGGGHTS costs between the fastest and the slowest measured job
of its rule (:data:`FIXED_JOB_RANGE_S`, small and large studies alike) and is expected at its
mean in the default run (:data:`FIXED_JOB_S`); a LIGGGHTS run of fixed length (no steady
test: the convergence study) is bounded by the spread of measured over predicted wall of the
calibration's jobs (:data:`RUN_RATIO_BAND`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from granflow.model import phase, sweep
from granflow.model.bed import bed_count
from granflow.model.scene import Scene, n_for_height

#: particle-steps per second on one rank (at DT_REF_S), and the wall seconds per LIGGGHTS
#: start and per Snakemake job of a LIGGGHTS job: fitted (non-negative least squares on the
#: jobs' wall seconds, benchmarks/calibrate_cost.py) to the 147 simulate and hstop_step jobs
#: of bed 1 of the default run of 2026-12-24 on 2 idle cores (67 min) and the 15 runs of the
#: convergence study (the jobs are kept in reference/speed/cost-jobs.json, and
#: tests/test_cost.py holds these to that fit). A job's wall is then within 11 % (the chains'
#: steps and the study's runs) to 14 % (the scenes) of its prediction, as the median. The
#: fit puts no cost on a start of its own: with Open MPI's singleton (0.2 s a start) the
#: starts' time is inside the per-job and per-particle-step parts.
THROUGHPUT_1RANK = 2.10e6
#: wall-time speedup of 2 MPI ranks (processors 2 1 1) over 1 rank: 1.4-1.7 on an idle machine
#: (benchmarks/mpi_ranks.py), ~1.8 for the N = 3125 scenes of the default run
#: (2026-12-12); none at N = 1875 while other jobs loaded the machine
SPEEDUP_2RANKS = 1.7
LIGGGHTS_START_S = 0.0
JOB_OVERHEAD_S = 1.64
#: the time step (s) of the jobs THROUGHPUT_1RANK is fitted to (the quick and smoke presets')
DT_REF_S = 1.0e-4
#: the share of a particle-step's cost at DT_REF_S that shrinks with the step: fitted with
#: the constants above (benchmarks/calibrate_cost.py) to the convergence study's runs at
#: dt = 1e-6 to 1e-4 s (reference/speed/cost-jobs.json, ``dt_runs``). Their neighbour lists
#: were rebuilt ~170 times per 0.49 s segment at every step from 2e-4 to 2e-5 s, so that
#: part of the cost goes with simulated time, the force loop with steps. A step above
#: DT_REF_S is priced as DT_REF_S: the runs at 2e-4 s cost per step what those at 1e-4 s did
#: (within 12 %)
DT_SHARE = 0.57
#: measured over predicted wall seconds of the calibration's LIGGGHTS jobs: the 10th and
#: 90th percentiles (benchmarks/calibrate_cost.py), the bounds of a run of fixed length
RUN_RATIO_BAND = (0.83, 1.25)
#: wall seconds of one job of each rule that runs no LIGGGHTS (the interpreter's start,
#: imports, the script's reading, fitting, drawing and writing): the mean of the column
#: ``s`` of its benchmark files in the same default run (57 hstop_summary jobs 0.8-2.4 s,
#: 5 + 6 figures 2.6-4.1 s, one job of each other rule; reference/speed/cost-jobs.json)
FIXED_JOB_S = {"hstop_summary": 1.27, "collect_hstop": 1.70, "collect_sweep": 2.95,
               "fit_laws": 2.52, "plot_gravity_figure": 3.54, "plot_vibration_figure": 3.01,
               "fig02": 4.83, "report_tables": 2.36, "headline": 4.35}
#: the fastest and the slowest job of each of those rules in the default run and in the
#: smoke and own-sweep runs (reference/speed/cost-jobs.json, ``fixed`` and ``fixed_small``):
#: a small study's collect, fit and figure jobs read less and take less
FIXED_JOB_RANGE_S = {"hstop_summary": (0.75, 2.40), "collect_hstop": (1.70, 1.70),
                     "collect_sweep": (0.87, 2.95), "fit_laws": (1.37, 2.52),
                     "plot_gravity_figure": (2.52, 4.08), "plot_vibration_figure": (2.62, 4.26),
                     "fig02": (2.21, 4.83), "report_tables": (2.25, 2.36),
                     "headline": (3.30, 4.35)}
#: a job of a rule without a measurement there (collect_phase, plot_fig01, the studies'
#: tables): priced as a figure is, between the fastest and slowest figure job
FIXED_DEFAULT_S = 3.5
FIXED_DEFAULT_RANGE_S = (2.2, 4.8)
#: wall seconds of a Snakemake start before its first job (imports, the Snakefile, the check
#: of the study's files, the plan): 3 s for the default run of 2026-12-24, which a nested
#: study (a ladder rung) pays again
SNAKEMAKE_START_S = 3.0
#: a reduce_profiles job: REDUCE_JOB_S (the interpreter, imports, the NaN scan of every
#: segment, writing) plus the dump rows (atoms and contacts) of its averaging segments at
#: REDUCE_ROWS_PER_S; fitted (benchmarks/calibrate_cost.py) to the 66 reduce_profiles jobs
#: of the default run (0.9 s to 4.6 s; reference/speed/cost-jobs.json, ``reduce``). A
#: reduction inside a job that is running already (the convergence study's) pays the rows only
REDUCE_JOB_S = 1.63
REDUCE_ROWS_PER_S = 5.5e5
#: contacts per flowing bead in a contact dump (dense pile, both directions not repeated)
CONTACTS_PER_BEAD = 3.0

#: bytes on disk per bead and snapshot of the binary atom dump (9 doubles: the id and the 8
#: reduced columns of granflow.engine.dump.ATOM_COLUMNS), per bead and snapshot of the text
#: contact dump (~3 contacts of 12 columns), and per atom of a restart, measured on the
#: vibration scene (N = 3125, 2026-12-15: 16.2 MB of atoms, then 8 doubles a bead, and
#: 16.4 MB of contacts per 0.49 s segment, 1.19 MB a restart)
ATOM_BYTES = 72.0
CONTACT_BYTES = 262.0
RESTART_BYTES = 380.0

BOUNDS = ("upper", "lower")
#: where a run lies between the two bounds, per rule: expected = lower + f (upper - lower),
#: in particle-steps and core-seconds alike. Measured on the jobs of bed 1 of the default run
#: of 2026-12-24 on 2 idle cores, with the constants above (benchmarks/default_run.py
#: --calibrate-seed 1; 67 min): its scenes lay at f = 0.34, its h_stop chains at f = 0.42.
#: The whole run predicted from bed 1: 80 min (+19 %; beds 2 and 3 cost less than bed 1).
#: The phase chains (``snakemake phase``, 20 chains of 5 probes on 2 idle cores, 47 min) lay
#: at f = 0.10: most probes of a Gamma bisection arrest within a segment or two
#: (benchmarks/calibrate_cost.py --phase, reference/speed/cost-jobs.json)
BETWEEN_BOUNDS = {"simulate": 0.34, "reduce_profiles": 0.0, "hstop_step": 0.42,
                  "phase_chain": 0.10}


@dataclass
class Disk:
    """Bytes of the runs: what stays after each run (``kept``) and its largest single run."""

    kept: float = 0.0
    peak_run: float = 0.0
    per_job: dict[str, float] = field(default_factory=dict)

    def add(self, name: str, kept: float, peak: float) -> None:
        self.per_job[name] = kept
        self.kept += kept
        self.peak_run = max(self.peak_run, peak)


def dump_bytes(scene: Scene, segments: int) -> float:
    """Atom and contact dumps of ``segments`` segments of ``scene``."""
    steps = segments * scene.steps(scene.timing.segment_time)
    atoms = (steps // scene.sample_every) * scene.n_particles * ATOM_BYTES
    contacts = (steps // scene.contact_sample_every) * scene.n_particles * CONTACT_BYTES
    return float(atoms + contacts)


@dataclass
class RuleCost:
    """Predicted cost of the jobs of one rule."""

    rule: str
    jobs: int = 0
    particle_steps: float = 0.0
    core_seconds: float = 0.0
    wall_seconds: float = 0.0  # sum over jobs, as if run one after the other
    longest_job_s: float = 0.0
    #: core-seconds of each job, by its name (a scene, an h_stop case and step, or "")
    per_job: dict[str, float] = field(default_factory=dict)

    def add(self, particle_steps: float, wall: float, ranks: int = 1, name: str = "") -> None:
        self.per_job[name or str(self.jobs)] = wall * ranks
        self.jobs += 1
        self.particle_steps += particle_steps
        self.wall_seconds += wall
        self.core_seconds += wall * ranks
        self.longest_job_s = max(self.longest_job_s, wall)


@dataclass
class Estimate:
    """Per-rule costs of one config under one flow-time bound."""

    bound: str
    rules: dict[str, RuleCost] = field(default_factory=dict)
    #: the longest chain of jobs that must run one after the other (an h_stop chain,
    #: or the longest simulate + its reduce)
    critical_path_s: float = 0.0
    throughput: float = THROUGHPUT_1RANK
    disk: Disk = field(default_factory=Disk)

    def rule(self, name: str) -> RuleCost:
        return self.rules.setdefault(name, RuleCost(name))

    @property
    def core_seconds(self) -> float:
        return sum(r.core_seconds for r in self.rules.values())

    @property
    def particle_steps(self) -> float:
        return sum(r.particle_steps for r in self.rules.values())

    def wall_seconds(self, cores: int) -> float:
        """Wall time on ``cores`` cores: perfect packing, but never below the critical path."""
        return max(self.core_seconds / max(cores, 1), self.critical_path_s)

    def as_rows(self) -> list[dict[str, Any]]:
        rows = [{"rule": r.rule, "jobs": r.jobs, "particle_steps": r.particle_steps,
                 "core_seconds": r.core_seconds, "core_hours": r.core_seconds / 3600}
                for r in self.rules.values()]
        rows.append({"rule": "total", "jobs": sum(r.jobs for r in self.rules.values()),
                     "particle_steps": self.particle_steps, "core_seconds": self.core_seconds,
                     "core_hours": self.core_seconds / 3600})
        return rows


def speedup(ranks: int) -> float:
    """Wall-time speedup of ``ranks`` MPI ranks over one (measured for 2, extrapolated)."""
    if ranks <= 1:
        return 1.0
    efficiency = SPEEDUP_2RANKS / 2
    return ranks * efficiency


def step_ratio(dt: float) -> float:
    """``dt`` over :data:`DT_REF_S`, at most 1 (a larger step costs as DT_REF_S does)."""
    return min(dt / DT_REF_S, 1.0)


def step_factor(dt: float) -> float:
    """Cost of a particle-step at time step ``dt`` over its cost at :data:`DT_REF_S`."""
    return (1.0 - DT_SHARE) + DT_SHARE * step_ratio(dt)


def run_wall(particle_steps: float, ranks: int, liggghts_starts: int,
             throughput: float = THROUGHPUT_1RANK, dt: float = DT_REF_S) -> float:
    """Wall seconds of a LIGGGHTS job: its particle-steps at time step ``dt`` plus
    start-up overheads."""
    return (particle_steps * step_factor(dt) / (throughput * speedup(ranks))
            + liggghts_starts * LIGGGHTS_START_S + JOB_OVERHEAD_S)


def reduce_wall(scene: Scene, average_segments: int) -> float:
    """Wall seconds of a reduce_profiles job of ``scene``'s averaging segments."""
    return REDUCE_JOB_S + reduce_rows(scene, average_segments) / REDUCE_ROWS_PER_S


def segments_for(seconds: float, scene: Scene) -> int:
    """Segments of ``timing.segment_time`` (whole periods) covering ``seconds`` of flow."""
    seg = scene.steps(scene.timing.segment_time) * scene.dt
    return max(1, math.ceil(seconds / seg - 1e-9)) if seconds > 0 else 0


def flow_segments(scene: Scene, config: Mapping[str, Any], bound: str) -> tuple[int, int]:
    """(transient segments, averaging segments) of a production run under ``bound``."""
    average = segments_for(scene.timing.average_time, scene)
    if bound == "upper":
        transient = segments_for(scene.timing.max_time, scene)
    elif bound == "lower":
        window = float(config["steady"]["window"])
        transient = min(segments_for(2 * window, scene), segments_for(scene.timing.max_time,
                                                                      scene))
    else:
        raise ValueError(f"bound = {bound!r}: allowed {BOUNDS}")
    return transient, average


def simulate_steps(scene: Scene, config: Mapping[str, Any], bound: str) -> tuple[int, int, int]:
    """(steps of settle + tilt, steps of flow, segments) of one production run."""
    settle = scene.preparation_steps()
    transient, average = flow_segments(scene, config, bound)
    seg_steps = scene.steps(scene.timing.segment_time)
    return settle, (transient + average) * seg_steps, transient + average


def reduce_rows(scene: Scene, average_segments: int) -> float:
    """Dump rows reduce_profiles reads: atoms at every sample, contacts at every contact sample."""
    seg_steps = scene.steps(scene.timing.segment_time)
    steps = average_segments * seg_steps
    atoms = (steps // scene.sample_every) * scene.n_particles
    contacts = (steps // scene.contact_sample_every) * scene.n_particles * CONTACTS_PER_BEAD
    return float(atoms + contacts)


def hstop_probes(config: Mapping[str, Any]) -> list[int]:
    """Expected probe N of one h_stop chain: n_max, n_min, then midpoints (module docstring)."""
    hs = config["hstop"]
    n_min, n_max = sweep.hstop_range(config)
    width = hs["h_max_over_d"] - hs["h_min_over_d"]
    k = max(0, math.ceil(math.log2(width / (2 * hs["tolerance_over_d"]))))
    n_probes = min(hs["max_probes"], 2 + k)
    mid = (n_min + n_max) // 2
    return ([n_max, n_min] + [mid] * (n_probes - 2))[:n_probes]


def stepdown_probes(config: Mapping[str, Any], bound: str) -> list[tuple[int, bool, float]]:
    """(N, fresh pile?, seconds of flow) of the probes a step-down chain may run
    (:class:`granflow.run.chain.StepPlan`).

    ``lower``: the lowest probe flows at once, one fresh pile for ``observation_time``.
    ``upper``: launched piles climb from the lowest probe to ``h_max_over_d`` (doubling
    steps, each arresting within one segment), that pile flows for ``observation_time``,
    then coarse cuts (``coarse_fraction``, each flowing) down to the lowest probe, then two
    one-step cuts (one flows, one arrests after half of ``observation_time``); at most
    ``max_probes`` probes in all.
    """
    hs, seg = config["hstop"], config["timing"]["segment_time"]
    n_min, n_max = sweep.hstop_range(config)
    t_obs = float(hs["observation_time"])
    if bound == "lower":
        return [(n_min, True, t_obs)]
    step = max(1, round(float(hs["step_over_d"]) * n_for_height(1.0, sweep.box(config))))
    probes: list[tuple[int, bool, float]] = []
    n, k = n_min, 0
    while n < n_max:
        probes.append((n, True, seg))
        n, k = min(n_max, n + step * 2 ** k), k + 1
    probes.append((n_max, True, t_obs))
    n = n_max
    while n > n_min:
        n = max(n_min, n - max(step, round(float(hs["coarse_fraction"]) * n)))
        probes.append((n, False, t_obs))
    probes += [(n + step, False, t_obs), (n, False, 0.5 * t_obs)]
    return probes[:int(hs["max_probes"])]


def estimate(config: Mapping[str, Any], bound: str = "upper",
             throughput: float = THROUGHPUT_1RANK,
             results: str | Path | None = None,
             runs: tuple[Mapping[str, Any], Mapping[str, Any]] | None = None) -> Estimate:
    """Predicted cost of every job of a validated config (``granflow.model.config.resolve``).

    ``runs`` are the scene and h_stop runs by directory name (:func:`granflow.model.sweep.
    scene_runs`, :func:`~granflow.model.sweep.hstop_runs`; default: every run of the config,
    once per seed). With ``results`` (the study's results folder), only what is left to run:
    a scene run whose simulate outputs (``scenes/<run>/run/manifest.json`` and its benchmark
    file) exist, and an h_stop chain whose first step, its benchmark and ``hstop.json``
    exist, are left out. A run's name carries every input that
    shapes it, so a config that changes one names a new run, which is then counted.
    """
    if bound not in BOUNDS:
        raise ValueError(f"bound = {bound!r}: allowed {BOUNDS}")
    if runs is None:
        runs = ({r.name: r for r in sweep.scene_runs(config)},
                {r.name: r for r in sweep.hstop_runs(config)})
    scene_runs, hstop_runs = runs
    est = Estimate(bound=bound, throughput=throughput)
    root = Path(results) if results is not None else None
    for name, run in scene_runs.items():
        if root is not None and _finished(root, f"scenes/{name}/run/manifest.json",
                                          f"benchmarks/simulate/{name}.tsv"):
            continue
        point = run.point
        ranks = sweep.ranks(config, point.n)
        scene = sweep.scene(config, point, mpi_ranks=ranks, seed=run.seed)
        settle, flow, n_seg = simulate_steps(scene, config, bound)
        ps = float(scene.n_particles) * (settle + flow)
        wall = run_wall(ps, ranks, 1 + n_seg, throughput, scene.dt)
        est.rule("simulate").add(ps, wall, ranks, name)
        _, average = flow_segments(scene, config, bound)
        rwall = reduce_wall(scene, average)
        est.rule("reduce_profiles").add(0.0, rwall, 1, name)
        est.critical_path_s = max(est.critical_path_s, wall + rwall)
        transient, _ = flow_segments(scene, config, bound)
        restart = (scene.n_particles + _bed_spheres(scene)) * RESTART_BYTES
        est.disk.add(name, dump_bytes(scene, average) + restart,
                     dump_bytes(scene, transient + average) + 2 * restart)
    left = {name: run for name, run in hstop_runs.items()
            if root is None or not _finished(root, f"hstop/{name}/step~0.json",
                                             f"benchmarks/hstop_step/{name}/step~0.tsv",
                                             f"hstop/{name}/hstop.json")}
    if left:
        hs = config["hstop"]
        ranks = sweep.hstop_ranks(config)
        if hs.get("protocol") == "step_down":
            plan = stepdown_probes(config, bound)
        else:
            probe_time = hs["probe_time"] if bound == "upper" else min(
                2 * hs["window"], hs["probe_time"])
            plan = [(n, i == 0, probe_time) for i, n in enumerate(hstop_probes(config))]
        for name, run in left.items():
            chain = 0.0
            for i, (n, fresh, probe_time) in enumerate(plan):
                scene = sweep.hstop_scene(config, run.case, n, mpi_ranks=ranks, seed=run.seed)
                n_seg = segments_for(probe_time, scene)
                steps = n_seg * scene.steps(scene.timing.segment_time)
                if fresh:  # a fresh pile is settled and tilted first
                    steps += scene.preparation_steps()
                ps = float(n) * steps
                wall = run_wall(ps, ranks, n_seg + (1 if fresh else 0), throughput,
                                scene.dt)
                est.rule("hstop_step").add(ps, wall, ranks, f"{name}/step~{i}")
                chain += wall
                atoms = n + _bed_spheres(scene)
                est.disk.add(f"{name}/step~{i}", atoms * RESTART_BYTES + n * ATOM_BYTES,
                             dump_bytes(scene, n_seg) + 2 * atoms * RESTART_BYTES)
            est.rule("hstop_summary").add(0.0, JOB_OVERHEAD_S, 1, name)
            est.critical_path_s = max(est.critical_path_s, chain + JOB_OVERHEAD_S)
        est.rule("collect_hstop").add(0.0, JOB_OVERHEAD_S)
    return est


def _between(lo: float, up: float, f: float) -> float:
    return lo + f * (up - lo)


def chain_of(job: str) -> str:
    """The h_stop chain of a ``hstop_step`` job name (``<case>/step~K``)."""
    return job.rsplit("/step~", 1)[0]


def expected(lower: Estimate, upper: Estimate,
             fractions: Mapping[str, float] | None = None) -> Estimate:
    """The expected cost: each rule's and each job's between ``lower`` and ``upper`` by its
    measured fraction (``fractions``, default :data:`BETWEEN_BOUNDS`; a rule without one,
    a fixed overhead, at its lower bound).

    A scene is a job of both bounds; an h_stop chain runs 1 probe at the lower bound and
    up to ``max_probes`` at the upper, so its expected cost is the chain's, kept under the
    chain's name (:func:`chain_of`) in ``per_job``."""
    fractions = BETWEEN_BOUNDS if fractions is None else fractions
    out = Estimate(bound="expected", throughput=lower.throughput, disk=lower.disk,
                   critical_path_s=_between(lower.critical_path_s, upper.critical_path_s,
                                            fractions.get("hstop_step", 0.0)))
    for name in dict.fromkeys([*lower.rules, *upper.rules]):
        lo, up = lower.rules.get(name, RuleCost(name)), upper.rules.get(name, RuleCost(name))
        f = fractions.get(name, 0.0)
        r = out.rule(name)
        r.jobs = lo.jobs
        r.particle_steps = _between(lo.particle_steps, up.particle_steps, f)
        r.core_seconds = _between(lo.core_seconds, up.core_seconds, f)
        r.wall_seconds = _between(lo.wall_seconds, up.wall_seconds, f)
        r.longest_job_s = _between(lo.longest_job_s, up.longest_job_s, f)
        if name == "hstop_step":
            chains: dict[str, list[float]] = {}
            for bound, rule in enumerate((lo, up)):
                for job, core_s in rule.per_job.items():
                    chains.setdefault(chain_of(job), [0.0, 0.0])[bound] += core_s
            r.per_job = {c: _between(a, b, f) for c, (a, b) in chains.items()}
        else:
            r.per_job = {job: _between(core_s, up.per_job.get(job, core_s), f)
                         for job, core_s in lo.per_job.items()}
    return out


def _finished(root: Path, *files: str) -> bool:
    """True when every file (a rule's outputs, as Snakemake sees them) exists under root."""
    return all((root / f).exists() for f in files)


def _bed_spheres(scene: Scene) -> int:
    """Bed spheres of the scene's base at its coverage (for the restart size)."""
    return bed_count(scene.lx, scene.ly, scene.bed_diameter, scene.bed.coverage)


def format_estimate(config: Mapping[str, Any], estimates: list[Estimate], cores: int = 2) -> str:
    """A table of core-hours per rule for each bound, and the wall time on ``cores`` cores."""
    names: list[str] = []
    for e in estimates:
        names += [n for n in e.rules if n not in names]
    head = " | ".join(f"{e.bound}: core-h (jobs)" for e in estimates)
    n_seeds = len(sweep.seeds(config))
    per_seed = f" x {n_seeds} seeds" if n_seeds > 1 else ""
    lines = [f"granflow estimate: fidelity {config.get('fidelity')}, "
             f"{len(sweep.points(config))} scenes, {len(sweep.hstop_cases(config))} h_stop "
             f"cases{per_seed}; throughput {estimates[0].throughput:.3g} flowing particle-steps/s per "
             f"rank, 2-rank speedup {SPEEDUP_2RANKS:g}",
             f"| rule | {head} |", "|---|" + "---|" * len(estimates)]
    for n in names:
        cells = []
        for e in estimates:
            r = e.rules.get(n, RuleCost(n))
            cells.append(f"{r.core_seconds / 3600:.3f} ({r.jobs})")
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    lines.append("| total | " + " | ".join(f"{e.core_seconds / 3600:.3f}"
                                           for e in estimates) + " |")
    lines.append(f"| wall on {cores} cores (h) | " + " | ".join(
        f"{e.wall_seconds(cores) / 3600:.2f}" for e in estimates) + " |")
    lines.append("| disk left (GB) | " + " | ".join(f"{e.disk.kept / 1e9:.2f}"
                                                 for e in estimates) + " |")
    lines.append("| largest run before pruning (GB) | " + " | ".join(
        f"{e.disk.peak_run / 1e9:.2f}" for e in estimates) + " |")
    if config["hstop"].get("protocol") == "step_down":
        chains = ("h_stop chains: upper, launched piles climbing to h_max_over_d, then cuts "
                  "each flowing for observation_time; lower, the lowest probe flowing at once")
    else:
        chains = "probes to probe_time (upper) or decided after two windows (lower)"
    lines.append("upper: every run to timing.max_time + average_time; lower: steady (or "
                 f"arrested) after two steady windows; {chains}"
                 + ("; expected: between the two where the quick preset's runs lay "
                    "(granflow.model.cost.BETWEEN_BOUNDS)." if any(
                        e.bound == "expected" for e in estimates) else "."))
    return "\n".join(lines)


def format_per_job(estimate: Estimate) -> str:
    """Core-hours and disk left of every scene and h_stop probe of one estimate."""
    lines = [f"per job ({estimate.bound} bound): | job | core-h | disk left (MB) |",
             "|---|---|---|"]
    for rule in ("simulate", "hstop_step"):
        r = estimate.rules.get(rule)
        for name, core_s in (r.per_job.items() if r else ()):
            lines.append(f"| {name} | {core_s / 3600:.4f} | "
                         f"{estimate.disk.per_job.get(name, 0.0) / 1e6:.1f} |")
    return "\n".join(lines)


def fixed_seconds(rule: str) -> float:
    """Wall seconds of one job of a rule that runs no LIGGGHTS (:data:`FIXED_JOB_S`)."""
    return FIXED_JOB_S.get(rule, FIXED_DEFAULT_S)


def fixed_range(rule: str) -> tuple[float, float]:
    """The fastest and slowest measured job of a rule that runs no LIGGGHTS
    (:data:`FIXED_JOB_RANGE_S`)."""
    return FIXED_JOB_RANGE_S.get(rule, FIXED_DEFAULT_RANGE_S)


def remaining(probes: list[float], step: int) -> float:
    """The part of a chain still to run when its step ``step`` is next: its probes from
    ``step`` on, and at least one probe (a chain longer than planned runs one more)."""
    if not probes:
        return 0.0
    return sum(probes[step:]) if step < len(probes) else probes[-1]


# ---- the phase diagram (`snakemake phase`, not in `all`) -----------------------------------
def phase_estimate(config: Mapping[str, Any], bound: str = "upper",
                   throughput: float = THROUGHPUT_1RANK) -> Estimate:
    """Predicted cost of the ``phase`` section's chains (:mod:`granflow.model.phase`): each
    chain runs :func:`granflow.model.phase.expected_probes` probes, the first on a fresh pile
    (settled and tilted, launched from flow), each at most ``hstop.probe_time`` (``upper``)
    or its first segment (``lower``: an arrest is called once half a ``hstop.window`` is
    still, :func:`granflow.run.hstop_search.sequential_verdict`)."""
    if bound not in BOUNDS:
        raise ValueError(f"bound = {bound!r}: allowed {BOUNDS}")
    est = Estimate(bound=bound, throughput=throughput)
    chains = phase.chains(config)
    if not chains:
        return est
    for chain in chains:
        ps_chain, wall_chain, ranks = phase_chain_cost(config, chain, bound, throughput)
        est.rule("phase_chain").add(ps_chain, wall_chain, ranks, chain.name)
        est.critical_path_s = max(est.critical_path_s, wall_chain + 2 * JOB_OVERHEAD_S)
    est.rule("collect_phase").add(0.0, JOB_OVERHEAD_S)
    est.rule("plot_fig01").add(0.0, JOB_OVERHEAD_S)
    return est


def phase_chain_cost(config: Mapping[str, Any], chain: phase.PhaseChain, bound: str,
                     throughput: float = THROUGHPUT_1RANK) -> tuple[float, float, int]:
    """(particle-steps, wall seconds, ranks) of one phase chain (:func:`phase_estimate`)."""
    hs = config["hstop"]
    ranks = phase.ranks(config)
    # an arrest may be called after its first half window (hstop_search.sequential_verdict)
    probe_time = hs["probe_time"] if bound == "upper" else min(hs["window"] / 2,
                                                               hs["probe_time"])
    wall_chain = ps_chain = 0.0
    for i in range(phase.expected_probes(config)):
        gamma = 0.0 if (i == 0 and chain.protocol == "rest") else config["phase"]["gamma_max"]
        scene = phase.scene(config, chain, gamma, fresh=i == 0, mpi_ranks=ranks)
        n_seg = segments_for(probe_time, scene)
        steps = n_seg * scene.steps(scene.timing.segment_time)
        if i == 0:
            steps += scene.preparation_steps()
        ps = float(scene.n_particles) * steps
        wall_chain += run_wall(ps, ranks, n_seg + (1 if i == 0 else 0), throughput,
                               scene.dt) - JOB_OVERHEAD_S
        ps_chain += ps
    return ps_chain, wall_chain + JOB_OVERHEAD_S, ranks


def format_phase_estimate(config: Mapping[str, Any], estimates: list[Estimate],
                          cores: int = 2) -> str:
    """The cost of `snakemake phase` under each bound (not part of the default run's)."""
    n = len(phase.chains(config))
    head = " | ".join(f"{e.bound}" for e in estimates)
    lines = [f"snakemake phase (not in `all`): {n} chains of at most "
             f"{phase.expected_probes(config)} probes inside the Gamma range",
             f"| | {head} |", "|---|" + "---|" * len(estimates),
             "| core-h | " + " | ".join(f"{e.core_seconds / 3600:.3f}" for e in estimates)
             + " |",
             f"| wall on {cores} cores (h) | " + " | ".join(
                 f"{e.wall_seconds(cores) / 3600:.2f}" for e in estimates) + " |"]
    return "\n".join(lines)
