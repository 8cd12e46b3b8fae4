"""Probe chains, run: one probe per step, resumable, for every chain of :mod:`granflow.run.chain`.

A chain directory ``root`` holds ``step~K.json`` (the chain after its K-th probe, written
atomically: ``protocol``, ``plan``, ``settings``, ``probes``, ``status`` and what the chain
adds, such as an h_stop chain's ``guess``) and ``probe~K/`` (the run directory of probe K).
Probe K continues from the last state of its source probe, its top beads deleted down to
its own bead count if it has fewer, or starts a fresh pile; its controller decides when it
is done (:func:`run_probe`). :func:`run_chain` runs a whole chain: a killed chain resumes at
its last finished step and its probe at the last finished segment, and a chain whose last
step was run under other settings starts afresh.

What a chain is made of, besides its plan, comes from a :class:`ProbeChain`: the h_stop
chains (:class:`granflow.run.hstop_chain.StepDownChain`) and Fig. 1's Gamma chains
(:class:`granflow.run.phase.GammaChain`).
"""

from __future__ import annotations

import json
import resource
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Protocol

import numpy as np

from granflow.core.atomic import atomic_write_text
from granflow.engine.dump import iter_snapshots
from granflow.model.scene import BEADS_PER_D3, BED_TYPE, Scene
from granflow.run import chain
from granflow.run.rundir import last_segment, probe_height_over_d
from granflow.run.simulate import Controller, simulate

Log = Callable[[str], None]


# ---- the files of a chain -----------------------------------------------------------------
def step_path(root: str | Path, k: int) -> Path:
    """The step file of a chain after its ``k``-th probe."""
    return Path(root) / f"step~{k}.json"


def probe_dir(root: str | Path, k: int) -> Path:
    """The run directory of probe ``k`` of the chain in ``root``."""
    return Path(root) / f"probe~{k}"


def last_step(root: str | Path) -> Path | None:
    """The last step file written in a chain directory, or None."""
    steps = sorted(Path(root).glob("step~*.json"), key=lambda p: int(p.stem.split("~")[1]))
    return steps[-1] if steps else None


@dataclass(frozen=True)
class Step:
    """A step file: its record, its plan and its probes."""

    record: dict[str, Any]
    plan: chain.StepPlan | chain.GammaPlan
    probes: list[chain.Probe]

    @property
    def status(self) -> chain.Status:
        return self.plan.status(self.probes)


def read_step(path: str | Path, protocol: str | None = None) -> Step:
    """A step file of any chain of the machine; ``protocol`` given: refused if another."""
    record = json.loads(Path(path).read_text())
    if protocol is not None and record.get("protocol") != protocol:
        raise ValueError(f"{path}: protocol = {record.get('protocol')!r}, expected "
                         f"{protocol!r}")
    plan = chain.plan_of(record.get("protocol"), record["plan"])
    return Step(record, plan, [chain.Probe.from_dict(p, plan.axis) for p in record["probes"]])


def write_step(path: str | Path, record: Mapping[str, Any]) -> None:
    """Write a step file (atomically: a killed writer leaves the previous state)."""
    atomic_write_text(path, json.dumps(record, indent=1))


# ---- one probe ----------------------------------------------------------------------------
@dataclass(frozen=True)
class ProbeOutcome:
    """What one probe run gives the chain: its verdict, height and cost."""

    verdict: chain.Verdict
    t_arrest: float | None
    h_over_d: float
    reason: str
    simulated_time: float
    wall_seconds: float
    cpu_seconds: float


def children_cpu_seconds() -> float:
    """CPU seconds (user + system) of this process's finished children: the LIGGGHTS runs."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def cut_height(atom_dump: Path, n_keep: int) -> float:
    """Height (m) below which exactly the ``n_keep`` lowest flowing beads of the last snapshot
    lie."""
    snap = None
    for snap in iter_snapshots([atom_dump]):
        pass
    if snap is None:
        raise ValueError(f"{atom_dump} holds no snapshot")
    z = np.sort(snap["z"][snap["type"] != BED_TYPE])
    if not 0 < n_keep < z.size:
        raise ValueError(f"cannot keep {n_keep} of the {z.size} beads of {atom_dump}")
    return float(0.5 * (z[n_keep - 1] + z[n_keep]))


def run_probe(scene: Scene, run_dir: Path, source: Path | None, *, controller: Controller,
              height_window: float, name: str, log: Log) -> ProbeOutcome:
    """Run one probe in ``run_dir`` (resuming what it finished) until ``controller`` is done:
    from the last state of the probe in ``source``, cut down to ``scene.n_particles`` beads
    if that has more, or a fresh pile. The verdict is the controller's (``flowing``,
    ``decided``); the height the free surface over the last ``height_window`` s."""
    restart, cut = None, None
    if source is not None:
        restart, dump = last_segment(source)
        n_source = int(json.loads((source / "scene.json").read_text())["n_particles"])
        cut = cut_height(dump, scene.n_particles) if scene.n_particles < n_source else None
    cpu_before = children_cpu_seconds()
    manifest = simulate(scene, run_dir, scene_name=f"{name} {run_dir}", log=log,
                        controller=controller, restart_from=restart, delete_above=cut,
                        reduced=False)
    verdict = manifest["verdict"]
    decided = bool(verdict.get("decided", True))
    word: chain.Verdict = ("flowing" if verdict["flowing"] else "arrested") if decided \
        else "undecided"
    return ProbeOutcome(verdict=word, t_arrest=verdict.get("t_arrest"),
                        h_over_d=probe_height_over_d(scene, run_dir, height_window),
                        reason=str(verdict["reason"]),
                        simulated_time=float(manifest["simulated_time"]),
                        wall_seconds=float(manifest["wall_seconds"]),
                        cpu_seconds=children_cpu_seconds() - cpu_before)


# ---- a chain ------------------------------------------------------------------------------
class Chain(Protocol):
    """What :func:`run_chain` runs: a directory, the settings its probes depend on (None:
    not recorded, a resumed chain is taken as it is), a cap, and one step at a time."""

    root: Path
    settings: Mapping[str, Any] | None
    max_probes: int

    def step(self, previous: Path | None, output: Path, log: Log) -> dict[str, Any]: ...


class ProbeChain:
    """A chain of the machine: a subclass gives its plan, its probes' scenes and how a probe
    is run; :meth:`step` is the same for all.

    Subclasses set ``root``, ``settings``, ``max_probes``, ``name`` (the chain's word in run
    names), ``allow_undecided`` and ``runner`` (:data:`Runner`)."""

    root: Path
    settings: Mapping[str, Any]
    max_probes: int
    name: str
    allow_undecided: bool
    runner: "Runner"

    def first_record(self, log: Log) -> dict[str, Any]:
        """The record before the first probe: ``protocol``, ``plan``, ``settings``, no
        ``probes``, ``status`` (and what the chain adds)."""
        raise NotImplementedError

    def plan(self, last: Step) -> chain.StepPlan | chain.GammaPlan:
        """The plan of the next probe, after the step ``last``: the one it records."""
        return last.plan

    def scene(self, nxt: chain.NextProbe) -> Scene:
        """The Scene of the probe ``nxt``."""
        raise NotImplementedError

    def controller(self) -> Controller:
        """What decides when one of its probes is done."""
        raise NotImplementedError

    def height_window(self, scene: Scene) -> float:
        """The s at a probe's end over which its height is averaged."""
        raise NotImplementedError

    def step(self, previous: Path | None, output: Path, log: Log) -> dict[str, Any]:
        """Run the chain's next probe and write the chain after it to ``output``; returns
        that record."""
        if previous is None:
            record = self.first_record(log)
            last = Step(record, chain.plan_of(record["protocol"], record["plan"]), [])
        else:
            last = read_step(previous)
            record = last.record
        probes = list(last.probes)
        plan = self.plan(last)
        nxt = plan.next_probe(probes)
        if nxt is None:
            raise chain.ChainError(f"the chain in {self.root} is over "
                                   f"({plan.status(probes)}): no probe left to run")
        k, axis = len(probes), plan.axis
        scene = self.scene(nxt)
        log(f"probe {k}: {axis.name} = {nxt.x:g}, " + (
            "a fresh pile" if nxt.source is None else
            f"from probe {nxt.source} ({axis.name} = {probes[nxt.source].x:g})"))
        source = None if nxt.source is None else probe_dir(self.root, nxt.source)
        outcome = self.runner(self, scene, probe_dir(self.root, k), source, log)
        if outcome.verdict == "undecided" and not self.allow_undecided:
            raise chain.ChainError(f"{probe_dir(self.root, k)}: stopped undecided "
                                   f"({outcome.reason}); its time limit must exceed the "
                                   "time its verdict needs")
        probe = chain.Probe(x=nxt.x, verdict=outcome.verdict, source=nxt.source,
                            h_over_d=outcome.h_over_d,
                            h_nominal_over_d=scene.n_particles / (BEADS_PER_D3 *
                                                                  scene.box.area_d2()),
                            t_arrest=outcome.t_arrest)
        probes.append(probe)
        log(f"probe {k}: h = {probe.h_over_d:.2f} d (N-based {probe.h_nominal_over_d:.2f} d),"
            f" {outcome.reason}")
        cost = {"simulated_time": outcome.simulated_time, "wall_seconds": outcome.wall_seconds,
                "cpu_seconds": outcome.cpu_seconds,
                "bead_seconds": scene.n_particles * outcome.simulated_time,
                "run": str(probe_dir(self.root, k)), "reason": outcome.reason}
        out = {**record, "probes": [*record["probes"], {**probe.to_dict(axis), **cost}],
               "status": plan.status(probes)}
        write_step(output, out)
        return out


#: runs one probe of a chain: (chain, scene, run directory, source directory, log)
Runner = Callable[[ProbeChain, Scene, Path, "Path | None", Log], ProbeOutcome]


def simulate_probe(ch: ProbeChain, scene: Scene, run_dir: Path, source: Path | None,
                   log: Log) -> ProbeOutcome:
    """The LIGGGHTS :data:`Runner`: :func:`run_probe` with the chain's controller."""
    return run_probe(scene, run_dir, source, controller=ch.controller(),
                     height_window=ch.height_window(scene), name=ch.name, log=log)


def run_chain(ch: Chain, log: Log = print) -> Path:
    """The whole chain in ``ch.root``, one step after another as the workflow's checkpoints
    run them, until it is over or ``ch.max_probes`` steps are done;
    a killed chain resumes at its last finished step (and its probe at the last finished
    segment). Returns the last step file."""
    root = Path(ch.root)
    root.mkdir(parents=True, exist_ok=True)
    latest = last_step(root)
    if ch.settings is not None and latest is not None:
        had = json.loads(latest.read_text()).get("settings")
        if had != json.loads(json.dumps(ch.settings)):
            # another search lived here: its probes (and the states later probes continued
            # from) are not this one's
            log(f"{root}: its probes were run under other settings ({had} -> "
                f"{dict(ch.settings)}): starting afresh")
            for path in sorted(root.iterdir()):
                shutil.rmtree(path) if path.is_dir() else path.unlink()
    previous: Path | None = None
    for k in range(int(ch.max_probes)):
        path = step_path(root, k)
        if not path.exists():
            ch.step(previous, path, log)
        previous = path
        # a chain stopped by a smaller cap goes on under a larger one
        if json.loads(path.read_text())["status"] not in ("probing", "max_probes"):
            break
    if previous is None:
        raise ValueError(f"max_probes = {ch.max_probes!r}: no step to run")
    return previous
