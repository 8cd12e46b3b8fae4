"""The h_stop chains on the chain machine: the step-down chain, the bisection's, their summary.

``hstop.protocol`` picks the protocol: ``step_down`` (the paper's, a :class:`StepDownChain`:
the plan :class:`granflow.run.chain.StepPlan` along N, run by :mod:`granflow.run.chain_run`)
or ``bisection`` (the earlier one, :mod:`granflow.run.hstop`, kept to measure one against the
other; a :class:`BisectionChain` runs its steps). :func:`chain_of` makes either from the
workflow's parameters; its ``step(previous, output, log)`` runs one probe (:func:`step`, the
workflow's checkpoint), :func:`granflow.run.chain_run.run_chain` a whole chain. A step file
says which protocol wrote it, so a summary never reads one as the other.

A step-down probe is cut from the last snapshot of its source probe, or, for an entry,
launched at theta (settled and tilted, no steeper launch), and run by
:class:`LayerController` (the layer's mobility per segment, cached as
``segNNNN.mobile.json``) until it arrests or has flowed for ``observation_time``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from granflow.core.atomic import atomic_write_text
from granflow.engine.dump import iter_snapshots
from granflow.model.scene import BED_TYPE, Scene
from granflow.model.sweep import HSTOP_SETTINGS
from granflow.run import chain, chain_run, hstop
from granflow.run.chain_run import Log, ProbeChain, Runner, simulate_probe
from granflow.run.hstop_search import Neighbour, guess_from
from granflow.run.rundir import RunState, Segment, run_time_series, segment_file
from granflow.run.simulate import Action, PrunedDumpsNeeded

STEP_DOWN = chain.StepPlan.PROTOCOL
#: the config keys of ``hstop`` that decide a step-down chain's probes and plan
SETTINGS_KEYS = HSTOP_SETTINGS[STEP_DOWN]


# ---- one step-down probe's verdict --------------------------------------------------------
def segment_mobility(scene: Scene, run_dir: Path, seg: Segment,
                     mobile_over_d: float) -> chain.Mobility:
    """The :class:`granflow.run.chain.Mobility` of the flowing beads over segment ``seg``,
    from its atom dump; kept in ``segNNNN.mobile.json`` beside it."""
    cache = run_dir / segment_file(seg.index, "mobile.json")
    if cache.exists():
        data = json.loads(cache.read_text())
        if data.get("mobile_over_d") == mobile_over_d and "mean_dx_over_d" in data:
            return chain.Mobility(float(data["mobile_fraction"]),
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
    mobility = chain.layer_mobility(np.array(times), ids, positions, box_lengths=lengths,
                                    d=scene.d, mobile_over_d=mobile_over_d)
    atomic_write_text(cache, json.dumps({"mobile_over_d": mobile_over_d,
                                         "mobile_fraction": mobility.fraction,
                                         "mean_dx_over_d": mobility.mean_dx_over_d}))
    return mobility


@dataclass
class LayerController:
    """Run a probe until its layer arrests or has flowed ``observation_time`` s
    (:func:`granflow.run.chain.layer_verdict`, one window per segment)."""

    observation_time: float
    mobile_over_d: float
    mobile_fraction: float

    def after_segment(self, scene: Scene, run_dir: Path, state: RunState) -> Action:
        run_time_series(scene, run_dir, state)  # the heights, and what pruning keeps
        ends = [seg.t_end - state.t_settled for seg in state.segments]
        mobility = [segment_mobility(scene, run_dir, seg, self.mobile_over_d)
                    for seg in state.segments]
        v = chain.layer_verdict(ends, mobility, observation_time=self.observation_time,
                                mobile_fraction_max=self.mobile_fraction,
                                mobile_over_d=self.mobile_over_d)
        state.verdict = {"steady": v.decided, "flowing": v.verdict == "flowing",
                         "decided": v.decided, "reason": v.reason, "t_arrest": v.t_arrest,
                         "mobile_fraction": mobility[-1].fraction,
                         "mean_dx_over_d": mobility[-1].mean_dx_over_d}
        return "done" if v.decided else "continue"


# ---- the step-down chain ------------------------------------------------------------------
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
        per_d, fill = hstop.scene_bed_geometry(scene)
        lowest = hstop.lowest_of(per_d, fill, n_min)
        if lowest >= n_max:
            raise chain.ChainError(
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


@dataclass(frozen=True)
class StepDownChain(ProbeChain):
    """An h_stop chain by the paper's step-down protocol at one (theta, Gamma).

    ``neighbours``: the other chains of the study on the same bed (``theta``, ``gamma``,
    ``root``); the entry comes from those finished (:meth:`first_record`)."""

    root: Path
    spec: ChainSpec
    settings: Mapping[str, Any]
    mpi_ranks: int = 1
    neighbours: Sequence[Mapping[str, Any]] = ()
    n_entry: int | None = None
    runner: Runner = field(default=simulate_probe)
    name: str = "hstop"
    allow_undecided: bool = False

    @classmethod
    def of(cls, root: str | Path, *, scene_params: Mapping, n_min: int, n_max: int,
           settings: Mapping[str, Any], **kw: Any) -> "StepDownChain":
        """The chain from the workflow's parameters (``settings``: at least its
        :data:`SETTINGS_KEYS`), its spec parsed once."""
        return cls(root=Path(root), spec=ChainSpec.of(scene_params, n_min, n_max),
                   settings={k: settings[k] for k in SETTINGS_KEYS}, **kw)

    @property
    def max_probes(self) -> int:
        return int(self.settings["max_probes"])

    def first_record(self, log: Log) -> dict[str, Any]:
        """The empty record: its plan, with the entry from a finished neighbour's h_stop plus
        ``entry_margin_over_d`` (the lowest probe without one; ``n_entry`` given: that bead
        count)."""
        spec, settings = self.spec, self.settings
        known = [k for k in (_neighbour(nb) for nb in self.neighbours) if k is not None]
        guess = None
        if self.n_entry is not None:
            n_entry = int(min(max(self.n_entry, spec.n_min), spec.n_max))
        else:
            guess = guess_from(float(spec.scene.theta_deg), float(spec.scene.vibration.gamma),
                               known, 0.0)
            n_entry = spec.n_min if guess is None else spec.n_of(
                guess.h_high + float(settings["entry_margin_over_d"]))
        plan = chain.StepPlan(
            n_entry=n_entry, n_min=spec.n_min, n_max=spec.n_max,
            step_n=max(1, int(round(float(settings["step_over_d"]) * spec.beads_per_d))),
            tolerance_over_d=float(settings["tolerance_over_d"]),
            coarse_fraction=float(settings["coarse_fraction"]),
            max_probes=int(settings["max_probes"]))
        log(f"plan: entry N = {n_entry} ("
            f"{'guess from ' + guess.source if guess else 'given, or no finished neighbour'})"
            f", steps of {plan.step_n} beads")
        return {"protocol": STEP_DOWN, "plan": plan.to_dict(), "settings": dict(settings),
                "probes": [], "status": "probing",
                "guess": None if guess is None else {"h_high": guess.h_high,
                                                     "source": guess.source}}

    def scene(self, nxt: chain.NextProbe) -> Scene:
        return self.spec.probe(int(nxt.x), self.settings, self.mpi_ranks)

    def controller(self) -> LayerController:
        return LayerController(observation_time=float(self.settings["observation_time"]),
                               mobile_over_d=float(self.settings["mobile_over_d"]),
                               mobile_fraction=float(self.settings["mobile_fraction"]))

    def height_window(self, scene: Scene) -> float:
        return scene.timing.segment_time


def _neighbour(nb: Mapping[str, Any]) -> Neighbour | None:
    """What a finished neighbouring chain knows (None while it probes)."""
    path = chain_run.last_step(nb["root"])
    if path is None:
        return None
    last = chain_run.read_step(path, STEP_DOWN)
    if last.record["status"] == "probing":
        return None
    b = last.plan.bracket(last.probes)
    h, hw = b.estimate(lambda p: p.h_over_d)
    kind = b.kind if b.kind in ("value", "upper_bound") else "undecided"
    hw = 0 if math.isnan(hw) else hw
    return Neighbour(theta=float(nb["theta"]), gamma=float(nb["gamma"]), kind=kind,
                     h_flow=h + hw, h_arrest=h - hw)


# ---- the bisection's chain ----------------------------------------------------------------
@dataclass(frozen=True)
class BisectionChain:
    """An h_stop chain by the bisection protocol (:func:`granflow.run.hstop.hstop_step`): its
    own step records (a bracket on N) and probe directories (``probe~N``, as its stored
    chains and their tools read them); it records no settings."""

    root: Path
    scene_params: Mapping
    n_min: int
    n_max: int
    hstop: Mapping[str, Any]
    mpi_ranks: int = 1
    neighbours: Sequence[Mapping[str, Any]] = ()

    @property
    def settings(self) -> None:
        """Not recorded in its steps: a resumed chain is taken as it is."""
        return None

    @property
    def max_probes(self) -> int:
        return int(self.hstop["max_probes"])

    def step(self, previous: Path | None, output: Path, log: Log) -> dict[str, Any]:
        s = self.hstop
        return hstop.hstop_step(previous, output, scene_params=self.scene_params,
                                n_min=self.n_min, n_max=self.n_max, probe_root=self.root,
                                threshold=s["threshold"], window=s["window"],
                                probe_time=s["probe_time"],
                                tolerance_over_d=s["tolerance_over_d"],
                                mpi_ranks=self.mpi_ranks, neighbours=self.neighbours, log=log)


def chain_of(protocol: str, root: str | Path, *, scene_params: Mapping, n_min: int,
             n_max: int, settings: Mapping[str, Any], mpi_ranks: int = 1,
             neighbours: Sequence[Mapping[str, Any]] = ()) -> StepDownChain | BisectionChain:
    """The chain of an h_stop case under ``protocol``; ``settings``: the ``hstop`` keys of
    the protocol (:func:`granflow.model.sweep.hstop_settings`) or the whole section."""
    if protocol == STEP_DOWN:
        return StepDownChain.of(root, scene_params=scene_params, n_min=n_min, n_max=n_max,
                                settings=settings, mpi_ranks=mpi_ranks,
                                neighbours=tuple(neighbours))
    if protocol == "bisection":
        return BisectionChain(root=Path(root), scene_params=scene_params, n_min=n_min,
                              n_max=n_max, hstop=settings, mpi_ranks=mpi_ranks,
                              neighbours=tuple(neighbours))
    raise ValueError(f"config key 'hstop.protocol' = {protocol!r}: allowed step_down, "
                     "bisection")


def step(previous: str | Path | None, output: str | Path, *, protocol: str,
         scene_params: Mapping, n_min: int, n_max: int, root: str | Path,
         settings: Mapping[str, Any], mpi_ranks: int = 1,
         neighbours: Sequence[Mapping[str, Any]] = (), log: Log = print) -> dict[str, Any]:
    """One step of the workflow's h_stop chain (the ``hstop_step`` checkpoint): the chain of
    :func:`chain_of` runs its next probe and writes the step file ``output``."""
    ch = chain_of(protocol, root, scene_params=scene_params, n_min=n_min, n_max=n_max,
                  settings=settings, mpi_ranks=mpi_ranks, neighbours=neighbours)
    return ch.step(None if previous is None else Path(previous), Path(output), log)


# ---- the summary --------------------------------------------------------------------------
def summary(step_json: str | Path, *, theta: float, gamma: float, lambda_over_d: float,
            tolerance_over_d: float) -> dict[str, Any]:
    """The h_stop of a finished chain of either protocol (the step file says which) in both
    heights where it has them, its settings and its cost."""
    record = json.loads(Path(step_json).read_text())
    if record.get("protocol") != STEP_DOWN:
        out = hstop.hstop_summary(step_json, theta=theta, gamma=gamma,
                                  lambda_over_d=lambda_over_d,
                                  tolerance_over_d=tolerance_over_d)
        return {**out, "protocol": "bisection"}
    last = chain_run.read_step(step_json, STEP_DOWN)
    b = last.plan.bracket(last.probes)
    h, hw = b.estimate(lambda p: p.h_over_d)
    hn, hwn = b.estimate(lambda p: p.h_nominal_over_d)
    raw = record["probes"]
    return {"theta": theta, "gamma": gamma, "lambda_over_d": lambda_over_d,
            "protocol": STEP_DOWN, "status": record["status"], "kind": b.kind,
            "h_stop_over_d": _none(h), "half_width_over_d": _none(hw),
            "h_stop_nominal_over_d": _none(hn), "half_width_nominal_over_d": _none(hwn),
            "observation_time": record["settings"]["observation_time"],
            "step_over_d": record["settings"]["step_over_d"],
            "n_probes": len(last.probes), "n_undecided": 0,
            "simulated_time": sum(p["simulated_time"] for p in raw),
            "wall_seconds": sum(p["wall_seconds"] for p in raw),
            "cpu_seconds": sum(p.get("cpu_seconds", 0.0) for p in raw),
            "bead_seconds": sum(p["bead_seconds"] for p in raw),
            "probes": raw}


def _none(x: float) -> float | None:
    return None if math.isnan(x) else float(x)
