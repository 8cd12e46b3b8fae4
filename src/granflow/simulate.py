"""Drive one scene through LIGGGHTS: settle and tilt, then segments until steady and averaged.

A run directory holds ``scene.json`` (what is simulated), the LIGGGHTS inputs and logs, one
atom dump and one contact dump per segment, the restart of the last finished segment and
``state.json`` (what is finished). Every file is written under a ``.part`` name and renamed
once complete, and ``state.json`` is replaced atomically after each segment, so a killed run
started again with the same command continues from its last finished segment and loses no
finished data. ``manifest.json`` is written last: its presence means the run is complete.

Which segments to run is decided after each one by a ``Controller``: keep going while the
flow is transient, then average over ``timing.average_time``, or give up at
``timing.max_time`` and say so (``steady = false``).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Literal, Protocol

from granflow import __version__, liggghts_input, liggghts_run
from granflow.liggghts_run import LiggghtsError
from granflow.scene import G, Scene

Action = Literal["continue", "average", "done", "give_up"]


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and an atomic rename."""
    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text)
    os.replace(tmp, path)


@dataclass
class Segment:
    index: int
    steps: int
    t_end: float
    atom_dump: str
    contact_dump: str
    phase: str  # "transient" or "average"

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class RunState:
    """What is finished in a run directory; saved to ``state.json`` after every step."""

    settled: bool = False
    t_settled: float = 0.0
    segments: list[Segment] = field(default_factory=list)
    averaging_since: int | None = None
    verdict: dict[str, Any] = field(default_factory=dict)
    wall_seconds: float = 0.0

    @property
    def t_now(self) -> float:
        return self.segments[-1].t_end if self.segments else self.t_settled

    def to_json(self) -> str:
        data = dict(self.__dict__)
        data["segments"] = [s.to_dict() for s in self.segments]
        return json.dumps(data, indent=1, sort_keys=True)

    @classmethod
    def load(cls, path: Path) -> "RunState":
        if not path.exists():
            return cls()
        data = json.loads(path.read_text())
        data["segments"] = [Segment(**s) for s in data.get("segments", [])]
        return cls(**data)


class Controller(Protocol):
    """Decides after each segment what the run does next."""

    def after_segment(self, scene: Scene, run_dir: Path, state: RunState) -> Action: ...


@dataclass
class FixedController:
    """Transient for ``transient_time`` s after tilting, then average ``average_time`` s.

    For tests and for runs whose steady state is known beforehand; production runs use
    :class:`granflow.steady.SteadyController`.
    """

    transient_time: float

    def after_segment(self, scene: Scene, run_dir: Path, state: RunState) -> Action:
        t_flow = state.t_now - state.t_settled
        if state.averaging_since is None:
            if t_flow >= self.transient_time - 1e-12:
                state.verdict = {"steady": False,
                                 "reason": "steady state not tested (fixed transient time)"}
                return "average"
            return "continue"
        return averaging_action(scene, state)


def averaging_action(scene: Scene, state: RunState) -> Action:
    """'done' once the averaging segments cover ``timing.average_time``, else 'continue'."""
    assert state.averaging_since is not None
    averaged = sum(s.steps for s in state.segments if s.phase == "average") * scene.dt
    return "done" if averaged >= scene.timing.average_time - 1e-9 else "continue"


@dataclass
class Progress:
    """Prints the run's progress at most every ``every`` seconds of wall time."""

    label: str
    log: Callable[[str], None]
    scene: Scene
    every: float = 30.0
    step0: int | None = None
    wall0: float = field(default_factory=time.monotonic)
    last_print: float = 0.0
    target_time: float = 0.0
    t_offset: float = 0.0
    stage: str = ""
    last_step: int = 0

    def start(self, stage: str, t_offset: float, target_time: float) -> None:
        self.stage, self.t_offset, self.target_time = stage, t_offset, target_time
        self.step0 = None
        self.wall0 = time.monotonic()

    def thermo(self, step: int) -> None:
        if self.step0 is None:  # rates count from the first thermo line, after start-up
            self.step0 = step
            self.wall0 = time.monotonic()
            return
        self.last_step = step
        now = time.monotonic()
        if now - self.last_print < self.every:
            return
        self.last_print = now
        done = step - self.step0
        rate = done / max(now - self.wall0, 1e-9)
        t_sim = self.t_offset + done * self.scene.dt
        left = max(self.target_time - t_sim, 0.0) / self.scene.dt / max(rate, 1e-9)
        self.log(f"[{self.label}] {self.stage}: t = {t_sim:.3f} s of at most "
                 f"{self.target_time:.3f} s simulated, {rate:,.0f} steps/s, "
                 f"time left <= {left:,.0f} s")


class Watchdog:
    """Reads LIGGGHTS thermo lines; stops a run whose beads blow up or escape."""

    def __init__(self, scene: Scene, n_flow: int, progress: Progress):
        vib = scene.vibration
        # faster than free fall over the whole run is numerical, not physical
        self.v_limit = (G * max(scene.timing.max_time, 1.0) + 10 * vib.amplitude * vib.omega
                        + 10 * math.sqrt(G * scene.d))
        self.z_low = -0.5 * scene.d
        self.n_flow = n_flow
        self.progress = progress

    def __call__(self, line: str) -> None:
        parts = line.split()
        if len(parts) != 6:
            return
        try:
            step, atoms = int(parts[0]), int(parts[1])
            _ke, v2max, zmax, zmin = (float(p) for p in parts[2:])
        except ValueError:
            return
        if not all(math.isfinite(v) for v in (v2max, zmax, zmin)):
            raise LiggghtsError(f"non-finite bead state at step {step} (NaN or inf)")
        if math.sqrt(max(v2max, 0.0)) > self.v_limit:
            raise LiggghtsError(
                f"energy blow-up at step {step}: a bead moves at {math.sqrt(v2max):.3g} m/s, "
                f"above the physical limit {self.v_limit:.3g} m/s; the time step is "
                "probably unstable")
        if zmin < self.z_low:
            raise LiggghtsError(f"beads escaped through the floor at step {step}: "
                                f"z_min = {zmin:.3g} m")
        self.progress.thermo(step)


def _physics(scene_dict: dict[str, Any]) -> dict[str, Any]:
    """A scene's parameters without how it is run (MPI ranks change no result)."""
    return {k: v for k, v in scene_dict.items() if k != "mpi_ranks"}


def _prepare(scene: Scene, run_dir: Path, scene_name: str) -> dict[str, Any]:
    """Start a fresh run directory, or keep it if it holds the same scene."""
    scene_json = run_dir / "scene.json"
    if scene_json.exists() and _physics(json.loads(scene_json.read_text())) != \
            _physics(scene.to_dict()):
        shutil.rmtree(run_dir)  # another scene lived here: its restarts are not ours
    run_dir.mkdir(parents=True, exist_ok=True)
    info_path = run_dir / "bed.json"
    if not info_path.exists() or not scene_json.exists():
        info = liggghts_input.write_scene_files(scene, run_dir, scene_name)
        atomic_write_text(info_path, json.dumps(info, indent=1))
    return json.loads(info_path.read_text())


def simulate(scene: Scene, run_dir: str | Path, *, controller: Controller,
             scene_name: str = "", log: Callable[[str], None] = print,
             restart_from: str | Path | None = None, delete_above: float | None = None,
             progress_every: float = 30.0) -> dict[str, Any]:
    """Run ``scene`` in ``run_dir`` until ``controller`` says done; return the manifest.

    Parameters
    ----------
    restart_from : path, optional
        Start from this restart instead of settling a fresh pile (h_stop probes).
    delete_above : float, optional
        With ``restart_from``: delete the beads whose centres lie above this height (m)
        before the first segment.
    """
    run_dir = Path(run_dir)
    manifest_path = run_dir / "manifest.json"
    info = _prepare(scene, run_dir, scene_name)
    state_path = run_dir / "state.json"
    state = RunState.load(state_path)
    label = scene_name or run_dir.name
    progress = Progress(label, log, scene, every=progress_every)
    last_save = time.monotonic()

    def save() -> None:
        """Add the wall time since the last save to the state, and write it atomically."""
        nonlocal last_save
        now = time.monotonic()
        state.wall_seconds += now - last_save
        last_save = now
        atomic_write_text(state_path, state.to_json())

    watchdog = Watchdog(scene, scene.n_particles, progress)

    requested = scene.timing.dt
    if abs(scene.dt - requested) > 1e-12 * requested:
        log(f"[{label}] time step lowered from the requested {requested:.6g} s to "
            f"{scene.dt:.6g} s so that the vibration period {scene.vibration.period:.6g} s "
            f"is exactly {scene.steps_per_period} steps")
    if state.segments:
        log(f"[{label}] resuming after segment {state.segments[-1].index} "
            f"(t = {state.t_now:.3f} s)")
    if not state.settled:
        if restart_from is not None:
            shutil.copyfile(restart_from, run_dir / "settled.restart.part")
            os.replace(run_dir / "settled.restart.part", run_dir / "settled.restart")
            state.t_settled = 0.0
        else:
            target = scene.preparation_steps()
            progress.start("settle and tilt", 0.0, target * scene.dt)
            settle = (run_dir / "settle.in").read_text().replace(
                "settled.restart", "settled.restart.part")
            (run_dir / "settle.run.in").write_text(settle)
            liggghts_run.run("settle.run.in", run_dir, run_dir / "settle.log",
                             ranks=scene.mpi_ranks, on_line=watchdog)
            os.replace(run_dir / "settled.restart.part", run_dir / "settled.restart")
            state.t_settled = target * scene.dt
        state.settled = True
        save()

    action: Action = "continue"
    if state.segments:
        action = "average" if state.averaging_since is not None else "continue"
        action = controller.after_segment(scene, run_dir, state)
    seg_steps = scene.steps(scene.timing.segment_time)
    while action in ("continue", "average"):
        # the limit is on the transient: a run found steady at the limit is still averaged
        if action == "continue" and state.averaging_since is None and \
                state.t_now - state.t_settled >= scene.timing.max_time - 1e-9:
            action = "give_up"
            break
        if action == "average" and state.averaging_since is None:
            state.averaging_since = len(state.segments) + 1
        k = len(state.segments) + 1
        restart_in = "settled.restart" if k == 1 else f"seg{k - 1:04d}.restart"
        names = {"atom_dump": f"seg{k:04d}.dump", "contact_dump": f"seg{k:04d}.contacts",
                 "restart_out": f"seg{k:04d}.restart"}
        text = liggghts_input.segment_input(
            scene, segment=k, restart_in=restart_in,
            restart_out=names["restart_out"] + ".part",
            atom_dump=names["atom_dump"] + ".part",
            contact_dump=names["contact_dump"] + ".part", segment_steps=seg_steps,
            delete_above=delete_above if (k == 1 and restart_from is not None) else None,
            scene_name=scene_name)
        (run_dir / f"seg{k:04d}.in").write_text(text)
        phase = "average" if state.averaging_since is not None else "transient"
        progress.start(f"segment {k} ({phase})", state.t_now,
                       state.t_settled + scene.timing.max_time + scene.timing.average_time)
        liggghts_run.run(f"seg{k:04d}.in", run_dir, run_dir / f"seg{k:04d}.log",
                         ranks=scene.mpi_ranks, on_line=watchdog)
        for key in ("atom_dump", "contact_dump", "restart_out"):
            os.replace(run_dir / (names[key] + ".part"), run_dir / names[key])
        state.segments.append(Segment(index=k, steps=seg_steps,
                                      t_end=state.t_now + seg_steps * scene.dt,
                                      atom_dump=names["atom_dump"],
                                      contact_dump=names["contact_dump"], phase=phase))
        old = run_dir / f"seg{k - 2:04d}.restart"
        if k > 2 and old.exists():
            old.unlink()  # keep the last two restarts only
        save()
        log(f"[{label}] segment {k} done: t = {state.t_now:.3f} s simulated, "
            f"{state.wall_seconds:.1f} s wall in total")
        action = controller.after_segment(scene, run_dir, state)

    steady = action == "done" and bool(state.verdict.get("steady", False))
    if action == "give_up":
        reason = str(state.verdict.get("reason") or "no verdict")
        if not reason.startswith("not steady"):
            reason = f"not steady at the time limit {scene.timing.max_time:g} s: {reason}"
        state.verdict = {**state.verdict, "steady": False, "reason": reason}
    save()
    manifest = {
        "scene_name": scene_name,
        "scene": scene.to_dict(),
        "steady": steady,
        "verdict": state.verdict,
        "n_bed": info["n_bed"],
        "bed_coverage": info["bed_coverage"],
        "bed_top": scene.bed_top,
        "dt": scene.dt,
        "dt_requested": scene.timing.dt,
        "steps_per_period": scene.steps_per_period,
        "samples_per_period": scene.timing.samples_per_period,
        "segments": [s.to_dict() for s in state.segments],
        "average_segments": [s.index for s in state.segments if s.phase == "average"],
        "simulated_time": state.t_now,
        "wall_seconds": state.wall_seconds,
        "liggghts_version": liggghts_run.version(),
        "granflow_version": __version__,
        "seed": scene.seed,
        "mpi_ranks": scene.mpi_ranks,
        "particle_steps": scene.n_particles * round(state.t_now / scene.dt),
    }
    atomic_write_text(manifest_path, json.dumps(manifest, indent=1, sort_keys=True))
    return manifest
