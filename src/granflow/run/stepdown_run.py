"""The paper's h_stop protocol, run: one probe per step, resumable (:mod:`granflow.run.stepdown`).

:func:`granflow.run.hstop_chain.run_chain` runs a whole chain. A chain directory holds
``step~K.json`` (the chain after its K-th probe: ``protocol``,
``plan``, ``settings``, ``probes``, ``status``, ``guess``) and ``probe~K/`` (the run directory
of probe K). Probe K is cut from the last snapshot of its source probe, or, for an entry,
launched at theta (settled and tilted, no steeper launch). Each probe is run by
:class:`LayerController` (the layer's mobility per segment, cached as
``segNNNN.mobile.json``) until it arrests or has flowed for ``observation_time``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from granflow.core.atomic import atomic_write_text
from granflow.engine.dump import iter_snapshots
from granflow.engine.liggghts_input import BED_TYPE
from granflow.model.scene import BEADS_PER_D3, Scene
from granflow.model.sweep import HSTOP_SETTINGS
from granflow.run import stepdown
from granflow.run.hstop import (children_cpu_seconds, cut_height, lowest_of,
                                scene_bed_geometry)
from granflow.run.hstop_search import Neighbour, guess_from
from granflow.run.rundir import (RunState, Segment, last_segment, probe_height_over_d,
                                 run_time_series, segment_file)
from granflow.run.simulate import Action, PrunedDumpsNeeded, simulate

#: the config keys of ``hstop`` that decide a step-down chain's probes and plan
SETTINGS_KEYS = HSTOP_SETTINGS[stepdown.PROTOCOL]


# ---- one probe's verdict ------------------------------------------------------------------
def segment_mobility(scene: Scene, run_dir: Path, seg: Segment,
                     mobile_over_d: float) -> stepdown.Mobility:
    """The :class:`granflow.run.stepdown.Mobility` of the flowing beads over segment
    ``seg``, from its atom dump; kept in ``segNNNN.mobile.json`` beside it."""
    cache = run_dir / segment_file(seg.index, "mobile.json")
    if cache.exists():
        data = json.loads(cache.read_text())
        if data.get("mobile_over_d") == mobile_over_d and "mean_dx_over_d" in data:
            return stepdown.Mobility(float(data["mobile_fraction"]),
                                     float(data["mean_dx_over_d"]))
    path = run_dir / seg.atom_dump
    if seg.kept not in ("all", "atoms") or not path.exists():
        raise PrunedDumpsNeeded(f"{path}: its mobility must be decided again from its dump")
    times, ids, positions, lengths = [], [], [], None
    for snap in iter_snapshots([path]):
        flowing = snap["type"] != BED_TYPE
        times.append(snap.timestep * scene.dt)
        ids.append(snap["id"][flowing].astype(np.int64))
        positions.append(np.column_stack([snap["x"], snap["y"], snap["z"]])[flowing])
        lengths = (float(np.diff(snap.box[0])[0]), float(np.diff(snap.box[1])[0]))
    mobility = stepdown.layer_mobility(np.array(times), ids, positions, box_lengths=lengths,
                                       d=scene.d, mobile_over_d=mobile_over_d)
    atomic_write_text(cache, json.dumps({"mobile_over_d": mobile_over_d,
                                         "mobile_fraction": mobility.fraction,
                                         "mean_dx_over_d": mobility.mean_dx_over_d}))
    return mobility


@dataclass
class LayerController:
    """Run a probe until its layer arrests or has flowed ``observation_time`` s
    (:func:`granflow.run.stepdown.layer_verdict`, one window per segment)."""

    observation_time: float
    mobile_over_d: float
    mobile_fraction: float

    def after_segment(self, scene: Scene, run_dir: Path, state: RunState) -> Action:
        run_time_series(scene, run_dir, state)  # the heights, and what pruning keeps
        ends = [seg.t_end - state.t_settled for seg in state.segments]
        mobility = [segment_mobility(scene, run_dir, seg, self.mobile_over_d)
                    for seg in state.segments]
        v = stepdown.layer_verdict(ends, mobility, observation_time=self.observation_time,
                                   mobile_fraction_max=self.mobile_fraction,
                                   mobile_over_d=self.mobile_over_d)
        state.verdict = {"steady": v.decided, "flowing": v.verdict == "flowing",
                         "decided": v.decided, "reason": v.reason, "t_arrest": v.t_arrest,
                         "mobile_fraction": mobility[-1].fraction,
                         "mean_dx_over_d": mobility[-1].mean_dx_over_d}
        return "done" if v.decided else "continue"


# ---- the chain ----------------------------------------------------------------------------
@dataclass(frozen=True)
class ChainSpec:
    """A chain's physics, parsed once from its scene parameters: the scene (at ``n_max``
    beads, one rank), the lowest and the largest probe, beads per d of height and the
    height (d) of the layer that fills the bed gaps."""

    scene: Scene
    n_min: int
    n_max: int
    beads_per_d: float
    fill_over_d: float

    @classmethod
    def of(cls, scene_params: Mapping, n_min: int, n_max: int) -> "ChainSpec":
        """``n_min``: the config's lowest probe (``hstop.h_min_over_d`` on the base), taken
        as the height wanted above the gap-filling layer
        (:func:`granflow.run.hstop.lowest_of`)."""
        scene = Scene.from_dict({**scene_params, "n_particles": n_max, "mpi_ranks": 1})
        per_d, fill = scene_bed_geometry(scene)
        lowest = lowest_of(per_d, fill, n_min)
        if lowest >= n_max:
            raise stepdown.ChainError(
                f"the lowest probe ({lowest} beads: hstop.h_min_over_d above the layer that "
                f"fills the bed gaps) is not below the largest ({n_max} beads, "
                "hstop.h_max_over_d): raise h_max_over_d")
        return cls(scene=scene, n_min=lowest, n_max=n_max, beads_per_d=per_d,
                   fill_over_d=fill)

    def probe(self, n: int, settings: Mapping[str, Any], mpi_ranks: int = 1) -> Scene:
        """The Scene of a probe of ``n`` beads: its time limit one segment past
        ``observation_time`` (the controller decides by then)."""
        timing = dataclasses.replace(
            self.scene.timing,
            max_time=float(settings["observation_time"]) + self.scene.timing.segment_time)
        return dataclasses.replace(self.scene, n_particles=int(n), mpi_ranks=int(mpi_ranks),
                                   timing=timing)

    def n_of(self, h_over_d: float) -> int:
        """The bead count of a layer ``h_over_d`` above the gap-filling one, in range."""
        n = math.ceil(self.beads_per_d * (self.fill_over_d + h_over_d))
        return int(min(max(n, self.n_min), self.n_max))


def probe_dir(root: str | Path, k: int) -> Path:
    """The run directory of probe ``k`` of the chain in ``root``."""
    return Path(root) / f"probe~{k}"


def read_chain(path: str | Path) -> tuple[dict[str, Any], list[stepdown.StepProbe],
                                          stepdown.StepPlan]:
    """A step file's record, its probes and its plan."""
    record = json.loads(Path(path).read_text())
    if record.get("protocol") != stepdown.PROTOCOL:
        raise ValueError(f"{path}: protocol = {record.get('protocol')!r}, expected "
                         f"{stepdown.PROTOCOL!r}")
    probes = [stepdown.StepProbe.from_dict(p) for p in record["probes"]]
    return record, probes, stepdown.StepPlan(**record["plan"])


def first_record(spec: ChainSpec, settings: Mapping[str, Any],
                 neighbours: Sequence[Mapping[str, Any]], log: Callable[[str], None],
                 n_entry: int | None = None) -> dict[str, Any]:
    """The empty record of a chain: its plan, with the entry from a finished neighbour's
    h_stop plus ``entry_margin_over_d`` (the lowest probe without one; ``n_entry`` given:
    that bead count)."""
    known = [k for k in (_neighbour(nb) for nb in neighbours) if k is not None]
    guess = None
    if n_entry is not None:
        n_entry = int(min(max(n_entry, spec.n_min), spec.n_max))
    else:
        guess = guess_from(float(spec.scene.theta_deg), float(spec.scene.vibration.gamma),
                           known, 0.0)
        n_entry = spec.n_min if guess is None else spec.n_of(
            guess.h_high + float(settings["entry_margin_over_d"]))
    plan = stepdown.StepPlan(
        n_entry=n_entry, n_min=spec.n_min, n_max=spec.n_max,
        step_n=max(1, int(round(float(settings["step_over_d"]) * spec.beads_per_d))),
        tolerance_over_d=float(settings["tolerance_over_d"]),
        coarse_fraction=float(settings["coarse_fraction"]),
        max_probes=int(settings["max_probes"]))
    log(f"plan: entry N = {n_entry} ("
        f"{'guess from ' + guess.source if guess else 'given, or no finished neighbour'})"
        f", steps of {plan.step_n} beads")
    return {"protocol": stepdown.PROTOCOL, "plan": plan.to_dict(),
            "settings": {k: settings[k] for k in SETTINGS_KEYS}, "probes": [],
            "status": "probing",
            "guess": None if guess is None else {"h_high": guess.h_high,
                                                 "source": guess.source}}


def _neighbour(nb: Mapping[str, Any]) -> Neighbour | None:
    """What a finished neighbouring chain knows (None while it probes)."""
    steps = sorted(Path(nb["root"]).glob("step~*.json"), key=lambda p: int(p.stem[5:]))
    if not steps:
        return None
    record, probes, plan = read_chain(steps[-1])
    if record["status"] == "probing":
        return None
    res = stepdown.result(probes, plan)
    kind = {"value": "value", "upper_bound": "upper_bound"}.get(res.kind, "undecided")
    h_flow = res.h_stop_over_d + (0 if math.isnan(res.half_width_over_d)
                                  else res.half_width_over_d)
    h_arrest = res.h_stop_over_d - (0 if math.isnan(res.half_width_over_d)
                                    else res.half_width_over_d)
    return Neighbour(theta=float(nb["theta"]), gamma=float(nb["gamma"]), kind=kind,
                     h_flow=h_flow, h_arrest=h_arrest)


def chain_step(previous: str | Path | None, output: str | Path, *, scene_params: Mapping,
               n_min: int, n_max: int, root: str | Path, settings: Mapping[str, Any],
               mpi_ranks: int = 1, neighbours: Sequence[Mapping[str, Any]] = (),
               log: Callable[[str], None] = print,
               n_entry: int | None = None) -> dict[str, Any]:
    """Run the chain's next probe (:func:`granflow.run.stepdown.next_probe`) and write the
    chain after it to ``output``; returns that record."""
    root = Path(root)
    spec = ChainSpec.of(scene_params, n_min, n_max)
    if previous is None:
        record = first_record(spec, settings, neighbours, log, n_entry)
        probes: list[stepdown.StepProbe] = []
        plan = stepdown.StepPlan(**record["plan"])
    else:
        record, probes, plan = read_chain(previous)
    nxt = stepdown.next_probe(probes, plan)
    if nxt is None:
        raise stepdown.ChainError(f"the chain in {root} is over "
                                  f"({stepdown.status(probes, plan)}): no probe left to run")
    k = len(probes)
    scene = spec.probe(nxt.n, settings, mpi_ranks)
    log(f"probe {k}: N = {nxt.n}, " + ("launched at theta" if nxt.source is None else
                                        f"cut from probe {nxt.source} (N = "
                                        f"{probes[nxt.source].n})"))
    outcome = run_probe(scene, probe_dir(root, k),
                        None if nxt.source is None else probe_dir(root, nxt.source),
                        settings, log)
    probe = stepdown.StepProbe(
        n=nxt.n, h_over_d=outcome.h_over_d,
        h_nominal_over_d=nxt.n / (BEADS_PER_D3 * scene.box.area_d2()),
        verdict=outcome.verdict, source=nxt.source, t_arrest=outcome.t_arrest)
    probes.append(probe)
    log(f"probe {k}: h = {probe.h_over_d:.2f} d (N-based {probe.h_nominal_over_d:.2f} d), "
        f"{outcome.reason}")
    cost = {"simulated_time": outcome.simulated_time, "wall_seconds": outcome.wall_seconds,
            "cpu_seconds": outcome.cpu_seconds,
            "bead_seconds": nxt.n * outcome.simulated_time,
            "run": str(probe_dir(root, k)), "reason": outcome.reason}
    out = {**record, "probes": [{**p.to_dict(), **c} for p, c in
                                zip(probes, [*record["probes"], cost])],
           "status": stepdown.status(probes, plan)}
    atomic_write_text(output, json.dumps(out, indent=1))
    return out


@dataclass(frozen=True)
class ProbeOutcome:
    """What one probe run gives the chain: its verdict, height and cost."""

    verdict: stepdown.Verdict
    t_arrest: float | None
    h_over_d: float
    reason: str
    simulated_time: float
    wall_seconds: float
    cpu_seconds: float


def run_probe(scene: Scene, run_dir: Path, source: Path | None, settings: Mapping[str, Any],
              log: Callable[[str], None]) -> ProbeOutcome:
    """Run one probe in ``run_dir`` (resuming what it finished): cut from the last state of
    the probe in ``source`` down to ``scene.n_particles`` beads, or launched at theta."""
    restart, cut = None, None
    if source is not None:
        restart, dump = last_segment(source)
        n_source = int(json.loads((source / "scene.json").read_text())["n_particles"])
        cut = cut_height(dump, scene.n_particles) if scene.n_particles < n_source else None
    cpu_before = children_cpu_seconds()
    controller = LayerController(observation_time=float(settings["observation_time"]),
                                 mobile_over_d=float(settings["mobile_over_d"]),
                                 mobile_fraction=float(settings["mobile_fraction"]))
    manifest = simulate(scene, run_dir, scene_name=f"hstop {run_dir}", log=log,
                        controller=controller, restart_from=restart, delete_above=cut,
                        reduced=False)
    verdict = manifest["verdict"]
    if not verdict.get("decided", False):
        raise stepdown.ChainError(f"{run_dir}: stopped undecided ({verdict.get('reason')}); "
                                  "timing.max_time must exceed hstop.observation_time")
    return ProbeOutcome(verdict="flowing" if verdict["flowing"] else "arrested",
                        t_arrest=verdict.get("t_arrest"),
                        h_over_d=probe_height_over_d(scene, run_dir, scene.timing.segment_time),
                        reason=str(verdict["reason"]),
                        simulated_time=float(manifest["simulated_time"]),
                        wall_seconds=float(manifest["wall_seconds"]),
                        cpu_seconds=children_cpu_seconds() - cpu_before)


def summary(step_json: str | Path, *, theta: float, gamma: float,
            lambda_over_d: float) -> dict[str, Any]:
    """The h_stop of a finished chain in both heights, its settings and its cost."""
    record, probes, plan = read_chain(step_json)
    res = stepdown.result(probes, plan)
    raw = record["probes"]
    return {"theta": theta, "gamma": gamma, "lambda_over_d": lambda_over_d,
            "protocol": stepdown.PROTOCOL, "status": record["status"],
            "kind": res.kind, "h_stop_over_d": _none(res.h_stop_over_d),
            "half_width_over_d": _none(res.half_width_over_d),
            "h_stop_nominal_over_d": _none(res.h_stop_nominal_over_d),
            "half_width_nominal_over_d": _none(res.half_width_nominal_over_d),
            "observation_time": record["settings"]["observation_time"],
            "step_over_d": record["settings"]["step_over_d"],
            "n_probes": len(probes), "n_undecided": 0,
            "simulated_time": sum(p["simulated_time"] for p in raw),
            "wall_seconds": sum(p["wall_seconds"] for p in raw),
            "cpu_seconds": sum(p.get("cpu_seconds", 0.0) for p in raw),
            "bead_seconds": sum(p["bead_seconds"] for p in raw),
            "probes": raw}


def _none(x: float) -> float | None:
    return None if math.isnan(x) else float(x)
