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

Hardening (issue 16):

* a segment counts as finished only when its outputs are verified complete
  (:mod:`granflow.engine.verify`: every dump snapshot whole and all of them there, the restart read
  back by LIGGGHTS); a failed verification discards the segment and runs it again, once in
  the same job, then the job fails naming the file and a rerun redoes it. A resumed run
  verifies the segments ``state.json`` calls finished and redoes those that are not;
* ``state.json`` records the controller's settings; a run resumed under other settings
  re-decides every segment with the current ones (the segments themselves do not depend on
  the controller), and drops the segments the new decision no longer needs;
* one writer per run directory: :func:`run_lock` holds an ``flock`` on ``<run_dir>.lock``,
  which the kernel releases when its holder dies.
"""

from __future__ import annotations

import dataclasses
import errno
import fcntl
import json
import math
import os
import shutil
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Literal, Protocol

import xarray as xr

from granflow import __version__
from granflow.core import provenance
from granflow.core.atomic import atomic_write_text, replacing
from granflow.engine import dump, liggghts_input, liggghts_run, verify
from granflow.engine.liggghts_run import LiggghtsError
from granflow.engine.verify import IncompleteOutputError
from granflow.model.scene import G, Scene
from granflow.reduce import profiles

Action = Literal["continue", "average", "done", "give_up"]


@dataclass
class Segment:
    index: int
    steps: int
    t_end: float
    atom_dump: str
    contact_dump: str
    phase: str  # "transient" or "average"
    #: which of the segment's dumps are still on disk: "all", "atoms", "last" (the atom
    #: dump's last snapshot only) or "none"; its time series, seg*.ts.nc, is always kept
    kept: str = "all"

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
    #: the settings of the controller that decided the segments (None: not recorded)
    controller: dict[str, Any] | None = None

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
    """Decides after each segment what the run does next (from the segments in ``state``
    only: a run decided again replays its segments one by one)."""

    def after_segment(self, scene: Scene, run_dir: Path, state: RunState) -> Action: ...


def controller_settings(controller: Controller) -> dict[str, Any]:
    """What decides a run's outcome besides its scene: the controller's type and fields."""
    fields = dataclasses.asdict(controller) if dataclasses.is_dataclass(controller) else {}
    return json.loads(json.dumps({"type": type(controller).__name__, **fields},
                                 sort_keys=True, default=str))


class RunLockedError(RuntimeError):
    """Another process is writing the run directory."""


@contextmanager
def run_lock(run_dir: str | Path) -> Iterator[Path]:
    """Hold the one-writer lock of ``run_dir`` (``<run_dir>.lock``, an ``flock``).

    The kernel drops the lock when its holder dies, so a killed job never leaves a stale
    lock; a second writer is refused at once, naming the holder's pid.
    """
    run_dir = Path(run_dir)
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    path = run_dir.with_name(run_dir.name + ".lock")
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            if err.errno not in (errno.EAGAIN, errno.EACCES):
                raise
            holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "unknown"
            raise RunLockedError(f"run directory {run_dir} is being written by another "
                                 f"process (pid {holder}, lock {path}); wait for it to end "
                                 "or kill it, then run again") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield path
    finally:
        os.close(fd)  # closing the descriptor releases the flock


@dataclass
class FixedController:
    """Transient for ``transient_time`` s after tilting, then average ``average_time`` s.

    For tests and for runs whose steady state is known beforehand; production runs use
    :class:`granflow.run.steady.SteadyController`.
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


def give_up_reason(scene: Scene, reason: str) -> str:
    """The verdict of a run that is not steady at ``timing.max_time``, from the last
    controller's ``reason`` (the one place that words it)."""
    if reason.startswith("not steady"):
        return reason
    return f"not steady at the time limit {scene.timing.max_time:g} s: {reason}"


# ---- what a run directory holds ----------------------------------------------------------
def segment_log(run_dir: Path, atom_dump: str) -> Path:
    """The LIGGGHTS log of the segment that wrote ``atom_dump``."""
    return run_dir / (Path(atom_dump).stem + ".log")


def last_segment(run_dir: str | Path) -> tuple[Path, Path]:
    """(restart, atom dump) of the last finished segment of a run (an h_stop probe, or a
    short convergence run, continues from it)."""
    run_dir = Path(run_dir)
    state = RunState.load(run_dir / "state.json")
    if not state.segments:
        raise ValueError(f"{run_dir} has no finished segment to start a probe from")
    last = state.segments[-1]
    return run_dir / f"seg{last.index:04d}.restart", run_dir / last.atom_dump


def run_time_series(scene: Scene, run_dir: Path, state: RunState) -> xr.Dataset:
    """Time series of the run's finished segments, each computed once from its atom dump and
    kept as ``segNNNN.ts.nc`` beside it (:func:`prune_dumps` keeps it, so that it outlives
    the segment's pruned dumps, and dies with a segment that is redone)."""
    parts: list[xr.Dataset] = []
    for seg in state.segments:
        path = run_dir / f"seg{seg.index:04d}.ts.nc"
        if path.exists():
            with xr.open_dataset(path) as cached:
                parts.append(cached.load())
            continue
        verify.check_finite(run_dir / seg.atom_dump, segment_log(run_dir, seg.atom_dump))
        ts = profiles.time_series([run_dir / seg.atom_dump], z0=scene.bed_top, dt=scene.dt,
                                  bed_type=liggghts_input.BED_TYPE, d=scene.d,
                                  density=scene.material.density)
        provenance.write_dataset(ts, path)
        parts.append(ts)
    if not parts:
        raise ValueError(f"no finished segment in {run_dir}")
    ts = xr.concat(parts, dim="time", combine_attrs="override") if len(parts) > 1 else parts[0]
    return ts.drop_duplicates("time")


@dataclass
class Progress:
    """Prints the run's progress at most every ``every`` seconds of wall time.

    Rates come from LIGGGHTS' own clock when the thermo line carries it (``cpu``: loop
    seconds of the current ``run`` command, reset by each one), so that output arriving in
    bursts through a pipe cannot distort them; else from the arrival times of the lines.
    """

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
    #: LIGGGHTS loop seconds of the stage's finished run commands, and the last cpu value
    loop_base: float = 0.0
    last_cpu: float = 0.0

    def start(self, stage: str, t_offset: float, target_time: float) -> None:
        self.stage, self.t_offset, self.target_time = stage, t_offset, target_time
        self.step0 = None
        self.wall0 = time.monotonic()
        self.loop_base = self.last_cpu = 0.0

    def thermo(self, step: int, cpu: float | None = None) -> None:
        if cpu is not None:
            if cpu < self.last_cpu:  # a new run command restarts LIGGGHTS' loop clock
                self.loop_base += self.last_cpu
            self.last_cpu = cpu
        if self.step0 is None:  # rates count from the first thermo line, after start-up
            self.step0 = step
            self.wall0 = time.monotonic()
            self.loop0 = self.loop_base + (cpu or 0.0)
            return
        self.last_step = step
        now = time.monotonic()
        if now - self.last_print < self.every:
            return
        self.last_print = now
        done = step - self.step0
        if cpu is not None:
            elapsed = self.loop_base + cpu - self.loop0
        else:
            elapsed = now - self.wall0
        rate = done / max(elapsed, 1e-9)
        t_sim = self.t_offset + done * self.scene.dt
        left = max(self.target_time - t_sim, 0.0) / self.scene.dt / max(rate, 1e-9)
        self.log(f"[{self.label}] {self.stage}: t = {t_sim:.3f} s of at most "
                 f"{self.target_time:.3f} s simulated, {rate:,.0f} steps/s, "
                 f"time left <= {left:,.0f} s")


class Watchdog:
    """Reads LIGGGHTS thermo lines; stops a run whose beads blow up or escape."""

    def __init__(self, scene: Scene, progress: Progress):
        vib = scene.vibration
        # faster than free fall over the whole run is numerical, not physical
        self.v_limit = (G * max(scene.timing.max_time, 1.0) + 10 * vib.amplitude * vib.omega
                        + 10 * math.sqrt(G * scene.d))
        self.z_low = -0.5 * scene.d
        self.progress = progress

    def __call__(self, line: str) -> None:
        parts = line.split()  # step atoms ke v2max zmax zmin [cpu]
        if len(parts) not in (6, 7):
            return
        try:
            step, _atoms = int(parts[0]), int(parts[1])
            _ke, v2max, zmax, zmin = (float(p) for p in parts[2:6])
            cpu = float(parts[6]) if len(parts) == 7 else None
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
        self.progress.thermo(step, cpu)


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
             progress_every: float = 30.0, keep_dumps: bool = False,
             reduced: bool = True) -> dict[str, Any]:
    """Run ``scene`` in ``run_dir`` until ``controller`` says done; return the manifest.

    Parameters
    ----------
    keep_dumps : bool, default False
        Keep every segment's dumps; by default :func:`prune_dumps` deletes, once the run is
        done, those no reducer reads again.
    reduced : bool, default True
        The run will be reduced to depth profiles (:func:`reduced_segments` keep their
        dumps); an h_stop probe is not (only its time series and last snapshot are read).
    restart_from : path, optional
        Start from this restart instead of settling a fresh pile (h_stop probes).
    delete_above : float, optional
        With ``restart_from``: delete the beads whose centres lie above this height (m)
        before the first segment.

    Raises
    ------
    RunLockedError
        Another process is writing ``run_dir``.
    IncompleteOutputError
        A segment's outputs failed their verification twice (e.g. the disk is full); the
        segment is not recorded and a rerun redoes it.
    """
    run_dir = Path(run_dir)
    kwargs = dict(controller=controller, scene_name=scene_name, log=log,
                  restart_from=restart_from, delete_above=delete_above,
                  progress_every=progress_every, keep_dumps=keep_dumps, reduced=reduced)
    with run_lock(run_dir):
        try:
            return _simulate(scene, run_dir, **kwargs)
        except PrunedDumpsNeeded as err:
            log(f"[{scene_name or run_dir.name}] {err}: starting the run afresh")
            shutil.rmtree(run_dir)
            return _simulate(scene, run_dir, **kwargs)


def _segment_files(run_dir: Path, index: int) -> list[Path]:
    return [run_dir / f"seg{index:04d}.{ext}"
            for ext in ("bin", "contacts", "ts.nc", "restart", "in", "log")]


def _in_progress(name: str) -> str:
    """The in-progress name of a segment output: ``.part`` before the suffix LIGGGHTS reads
    its format from (``seg0001.part.bin`` stays binary), else appended."""
    stem, dot, ext = name.rpartition(".")
    return f"{stem}.part.bin" if dot and ext == "bin" else name + ".part"


def _verify_segment(scene: Scene, run_dir: Path, atom_dump: Path, contact_dump: Path,
                    restart: Path | None, steps: int) -> None:
    """Raise :class:`IncompleteOutputError` unless a segment's outputs are all complete."""
    atoms = verify.check_dump(atom_dump, steps, scene.sample_every)
    verify.check_dump(contact_dump, steps, scene.contact_sample_every)
    if restart is not None:
        verify.check_restart_readable(restart, atoms.last_rows)


def _first_unverified(scene: Scene, run_dir: Path, state: RunState) -> int | None:
    """Index in ``state.segments`` of the first segment whose outputs fail verification."""
    for i, seg in enumerate(state.segments):
        last = i == len(state.segments) - 1
        try:
            if seg.kept == "all":
                _verify_segment(scene, run_dir, run_dir / seg.atom_dump,
                                run_dir / seg.contact_dump,
                                run_dir / f"seg{seg.index:04d}.restart" if last else None,
                                seg.steps)
            else:  # pruned dumps: its time series stands for it
                if seg.kept == "atoms":
                    verify.check_dump(run_dir / seg.atom_dump, seg.steps, scene.sample_every)
                elif seg.kept == "last":
                    if len(verify.check_dump(run_dir / seg.atom_dump).timesteps) != 1:
                        raise IncompleteOutputError(f"{seg.atom_dump}: not one snapshot")
                elif not (run_dir / f"seg{seg.index:04d}.ts.nc").exists():
                    raise IncompleteOutputError(f"segment {seg.index}: dumps pruned and no "
                                                "time series")
                if last:
                    verify.check_restart_readable(run_dir / f"seg{seg.index:04d}.restart")
        except (IncompleteOutputError, OSError):
            return i
    return None


def reduced_segments(scene: Scene, state: RunState) -> list[Segment]:
    """The segments whose dumps the depth profiles average: the averaging segments, or, for
    a run that gave up unsteady, those of its last ``timing.average_time``."""
    chosen = [s for s in state.segments if s.phase == "average"]
    if not chosen and state.segments:
        n = max(1, math.ceil(scene.timing.average_time / scene.timing.segment_time - 1e-9))
        chosen = state.segments[-n:]
    return chosen


class PrunedDumpsNeeded(RuntimeError):
    """Segments decided again under new settings need dumps that were pruned."""


def prune_dumps(run_dir: Path, scene: Scene, state: RunState, reduced: bool = True) -> int:
    """Delete the dumps no reducer reads again; return the bytes freed.

    Kept: the dumps of :func:`reduced_segments`, the last snapshot of the last segment (an
    h_stop probe thins the next probe from it), the atom dump of a segment without its
    time series (``seg*.ts.nc``, written by the steady and probe controllers) and the last
    restart (earlier ones and ``settled.restart`` go).
    The time series stays, so the steady state can be decided again if the settings change;
    a re-decision that would average a pruned segment starts the run afresh.
    """
    keep = {s.index for s in reduced_segments(scene, state)} if reduced else set()
    freed = 0
    for i, seg in enumerate(state.segments):
        if seg.index in keep:
            continue
        last = i == len(state.segments) - 1
        has_series = (run_dir / f"seg{seg.index:04d}.ts.nc").exists()
        targets = [seg.contact_dump] if last or not has_series else [seg.atom_dump,
                                                                      seg.contact_dump]
        for name in targets:
            path = run_dir / name
            if path.exists():
                freed += path.stat().st_size
                path.unlink()
        seg.kept = "atoms" if len(targets) == 1 else "none"
        if last and has_series and dump.is_binary(seg.atom_dump):
            freed += _keep_last_snapshot(run_dir / seg.atom_dump)
            seg.kept = "last"
    if state.segments:  # a finished run continues (or is thinned) from its last restart only
        last_restart = f"seg{state.segments[-1].index:04d}.restart"
        for path in [run_dir / "settled.restart", *run_dir.glob("seg*.restart")]:
            if path.name != last_restart and path.exists():
                freed += path.stat().st_size
                path.unlink()
    return freed


def _keep_last_snapshot(path: Path) -> int:
    """Rewrite a binary atom dump with its last snapshot only (atomically); bytes freed."""
    size = path.stat().st_size
    snap = None
    for snap in dump.iter_snapshots([path]):
        pass
    if snap is None:
        return 0
    with replacing(path, tmp=path.with_name(_in_progress(path.name))) as part:
        part.write_bytes(dump.binary_snapshot(snap.timestep,
                                              {k: snap[k] for k in snap.columns}, snap.box))
    return size - path.stat().st_size


def _simulate(scene: Scene, run_dir: Path, *, controller: Controller, scene_name: str,
              log: Callable[[str], None], restart_from: str | Path | None,
              delete_above: float | None, progress_every: float,
              keep_dumps: bool, reduced: bool) -> dict[str, Any]:
    manifest_path = run_dir / "manifest.json"
    info = _prepare(scene, run_dir, scene_name)
    state_path = run_dir / "state.json"
    state = RunState.load(state_path)
    label = scene_name or run_dir.name
    redecide = False
    if state.segments:
        bad = _first_unverified(scene, run_dir, state)
        if bad is not None:
            seg = state.segments[bad]
            prev = run_dir / (f"seg{seg.index - 1:04d}.restart" if bad else "settled.restart")
            if prev.exists():
                log(f"[{label}] segment {seg.index} is recorded as finished but its outputs "
                    f"are incomplete: redoing it and the segments after it")
                for later in state.segments[bad:]:
                    for path in _segment_files(run_dir, later.index):
                        path.unlink(missing_ok=True)
                state.segments = state.segments[:bad]
                redecide = True
            else:
                log(f"[{label}] segment {seg.index} is recorded as finished but its outputs "
                    f"are incomplete and the restart before it is gone: starting afresh")
                shutil.rmtree(run_dir)
                info = _prepare(scene, run_dir, scene_name)
                state = RunState()
    settings = controller_settings(controller)
    reuse: list[Segment] = []
    if state.segments and (redecide or state.controller != settings):
        if not redecide:
            log(f"[{label}] the run's segments were decided under other settings "
                f"({state.controller} -> {settings}): deciding them again")
        reuse, state.segments = state.segments, []
        state.averaging_since, state.verdict = None, {}
    state.controller = settings
    progress = Progress(label, log, scene, every=progress_every)
    last_save = time.monotonic()

    def save() -> None:
        """Add the wall time since the last save to the state, and write it atomically."""
        nonlocal last_save
        now = time.monotonic()
        state.wall_seconds += now - last_save
        last_save = now
        atomic_write_text(state_path, state.to_json())

    watchdog = Watchdog(scene, progress)

    requested = scene.timing.dt
    if abs(scene.dt - requested) > 1e-12 * requested:
        log(f"[{label}] time step lowered from the requested {requested:.6g} s to "
            f"{scene.dt:.6g} s so that the vibration period {scene.vibration.period:.6g} s "
            f"is exactly {scene.steps_per_period} steps")
    if state.segments or reuse:
        last = (state.segments or reuse)[-1]
        log(f"[{label}] resuming after segment {last.index} (t = {last.t_end:.3f} s)")
    if not state.settled:
        if restart_from is not None:
            with replacing(run_dir / "settled.restart") as part:  # whole and verified
                shutil.copyfile(restart_from, part)
                verify.check_restart_header(part)
            state.t_settled = 0.0
        else:
            target = scene.preparation_steps()
            progress.start("settle and tilt", 0.0, target * scene.dt)
            with replacing(run_dir / "settled.restart") as part:  # whole and read back
                settle = (run_dir / "settle.in").read_text().replace("settled.restart",
                                                                     part.name)
                (run_dir / "settle.run.in").write_text(settle)
                liggghts_run.run("settle.run.in", run_dir, run_dir / "settle.log",
                                 ranks=scene.mpi_ranks, on_line=watchdog)
                verify.check_restart_readable(part)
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
        phase = "average" if state.averaging_since is not None else "transient"
        if reuse:  # a segment run before, decided again under the current settings
            seg = reuse.pop(0)
            seg.phase = phase
            state.segments.append(seg)
            save()
            action = controller.after_segment(scene, run_dir, state)
            continue
        restart_in = "settled.restart" if k == 1 else f"seg{k - 1:04d}.restart"
        names = {"atom_dump": f"seg{k:04d}.bin", "contact_dump": f"seg{k:04d}.contacts",
                 "restart_out": f"seg{k:04d}.restart"}
        parts = {key: run_dir / _in_progress(name) for key, name in names.items()}
        text = liggghts_input.segment_input(
            scene, segment=k, restart_in=restart_in,
            restart_out=parts["restart_out"].name, atom_dump=parts["atom_dump"].name,
            contact_dump=parts["contact_dump"].name, segment_steps=seg_steps,
            delete_above=delete_above if (k == 1 and restart_from is not None) else None,
            scene_name=scene_name)
        (run_dir / f"seg{k:04d}.in").write_text(text)
        for attempt in (1, 2):
            progress.start(f"segment {k} ({phase})", state.t_now,
                           state.t_settled + scene.timing.max_time + scene.timing.average_time)
            liggghts_run.run(f"seg{k:04d}.in", run_dir, run_dir / f"seg{k:04d}.log",
                             ranks=scene.mpi_ranks, on_line=watchdog)
            try:
                _verify_segment(scene, run_dir, parts["atom_dump"], parts["contact_dump"],
                                parts["restart_out"], seg_steps)
                break
            except IncompleteOutputError as err:
                for path in parts.values():
                    path.unlink(missing_ok=True)
                why = (f"{err} (a full disk or a killed writer?): segment {k} is not "
                       "counted as finished")
                if attempt == 2:
                    raise IncompleteOutputError(f"{why}; a rerun runs it again") from None
                log(f"[{label}] segment {k}: {why}; it is run again")
        for key in ("atom_dump", "contact_dump", "restart_out"):
            os.replace(parts[key], run_dir / names[key])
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

    for seg in reuse:  # run before, not needed under the current settings
        log(f"[{label}] segment {seg.index} is not needed under the current settings: "
            "deleted")
        for path in _segment_files(run_dir, seg.index):
            path.unlink(missing_ok=True)
    if reduced and any(s.kept != "all" for s in reduced_segments(scene, state)):
        raise PrunedDumpsNeeded(f"{run_dir}: the segments to average under the current "
                                "settings had their dumps pruned")
    if not keep_dumps:
        freed = prune_dumps(run_dir, scene, state, reduced=reduced)
        if freed:
            log(f"[{label}] {freed / 1e6:.1f} MB of dumps no reducer reads deleted (their "
                "time series kept)")
    steady = action == "done" and bool(state.verdict.get("steady", False))
    if action == "give_up":
        reason = give_up_reason(scene, str(state.verdict.get("reason") or "no verdict"))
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
        "reduced_segments": [s.index for s in reduced_segments(scene, state)],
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
