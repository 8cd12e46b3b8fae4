"""Drive one scene through LIGGGHTS: settle and tilt, then segments until steady and averaged.

The run directory (:mod:`granflow.run.rundir`) holds what is simulated, the segments and
``state.json`` (what is finished). Every file is written under a ``.part`` name and renamed
once complete, and ``state.json`` is replaced atomically after each segment, so a killed run
started again with the same command continues from its last finished segment and loses no
finished data. ``manifest.json`` is written last: its presence means the run is complete.

Which segments to run is decided after each one by a ``Controller``: keep going while the
flow is transient, then average over ``timing.average_time``, or give up at
``timing.max_time`` and say so (``steady = false``).

What a run guards against:

* a segment counts as finished only when its outputs are verified complete
  (:mod:`granflow.engine.verify`: every dump snapshot whole and all of them there, the restart read
  back by LIGGGHTS); a failed verification discards the segment and runs it again, once in
  the same job, then the job fails naming the file and a rerun redoes it. A resumed run
  verifies the segments ``state.json`` calls finished and redoes those that are not;
* ``state.json`` records the controller's settings; a run resumed under other settings
  re-decides every segment with the current ones (the segments themselves do not depend on
  the controller), and drops the segments the new decision no longer needs;
* one writer per run directory: :func:`granflow.run.rundir.run_lock`.

A run is :func:`simulate`: :func:`_resume` (what of the directory is kept),
:func:`_settle`, :func:`_run_segments` (one :func:`_run_segment` each) and :func:`_finish`.
"""

from __future__ import annotations

import dataclasses
import errno
import json
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Literal, Protocol

from granflow import __version__
from granflow.core import files
from granflow.core.atomic import atomic_write_text, replacing
from granflow.engine import liggghts_input, liggghts_run, verify
from granflow.engine.verify import IncompleteOutputError
from granflow.model.scene import Scene
from granflow.run.monitor import Progress, Watchdog
# the run directory's API, used here and imported from here by the run's callers
from granflow.run.rundir import (SETTLED_RESTART, RunLockedError, RunState, Segment,
                                 in_progress, last_segment, prune_dumps, reduced_segments,
                                 run_lock, run_time_series, segment_file, segment_files)

__all__ = ["Action", "Controller", "FixedController", "PrunedDumpsNeeded", "Progress",
           "RunLockedError", "RunState", "Segment", "Watchdog", "averaging_action",
           "controller_settings", "give_up_reason", "last_segment", "prune_dumps",
           "reduced_segments", "run_lock", "run_time_series", "simulate"]

Action = Literal["continue", "average", "done", "give_up"]


class Controller(Protocol):
    """Decides after each segment what the run does next (from the segments in ``state``
    only: a run decided again replays its segments one by one)."""

    def after_segment(self, scene: Scene, run_dir: Path, state: RunState) -> Action: ...


def controller_settings(controller: Controller) -> dict[str, Any]:
    """What decides a run's outcome besides its scene: the controller's type and fields."""
    fields = dataclasses.asdict(controller) if dataclasses.is_dataclass(controller) else {}
    return json.loads(json.dumps({"type": type(controller).__name__, **fields},
                                 sort_keys=True, default=str))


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


def simulate(scene: Scene, run_dir: str | Path, *, controller: Controller,
             scene_name: str = "", log: Callable[[str], None] = print,
             restart_from: str | Path | None = None, delete_above: float | None = None,
             progress_every: float = 30.0, keep_dumps: bool = False,
             reduced: bool = True, reset_timestep: bool = False) -> dict[str, Any]:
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
    reset_timestep : bool, default False
        With ``restart_from`` written by another scene (another time step): start the step
        count at 0 in the first segment, so that its dumps fall on this scene's intervals.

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
                  progress_every=progress_every, keep_dumps=keep_dumps, reduced=reduced,
                  reset_timestep=reset_timestep)
    with run_lock(run_dir):
        try:
            return _simulate(scene, run_dir, **kwargs)
        except PrunedDumpsNeeded as err:
            log(f"[{scene_name or run_dir.name}] {err}: starting the run afresh")
            shutil.rmtree(run_dir)
            return _simulate(scene, run_dir, **kwargs)
        except OSError as err:  # a file granflow writes: the disk named, with its free space
            if err.errno not in (errno.ENOSPC, errno.EDQUOT):
                raise
            disk = files.full_disk(run_dir, known=True) or "the disk is full"
            raise IncompleteOutputError(f"{disk}; {err.filename or run_dir}: {err.strerror}; "
                                        "a rerun goes on from the last finished segment"
                                        ) from None



class PrunedDumpsNeeded(RuntimeError):
    """Segments decided again under new settings need dumps that were pruned."""


# ---- checking what a run directory holds -------------------------------------------------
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


def _verify_segment(scene: Scene, run_dir: Path, atom_dump: Path, contact_dump: Path,
                    restart: Path | None, steps: int) -> None:
    """Raise :class:`IncompleteOutputError` unless a segment's outputs are all complete."""
    atoms = verify.check_dump(atom_dump, steps, scene.sample_every)
    verify.check_dump(contact_dump, steps, scene.contact_sample_every)
    if restart is not None:
        verify.check_restart_readable(restart, atoms.last_rows)


def _verify_pruned(scene: Scene, run_dir: Path, seg: Segment) -> None:
    """Raise :class:`IncompleteOutputError` unless what a pruned segment kept is complete:
    its time series stands for its deleted dumps."""
    if seg.kept == "atoms":
        verify.check_dump(run_dir / seg.atom_dump, seg.steps, scene.sample_every)
    elif seg.kept == "last":
        if len(verify.check_dump(run_dir / seg.atom_dump).timesteps) != 1:
            raise IncompleteOutputError(f"{seg.atom_dump}: not one snapshot")
    elif not (run_dir / segment_file(seg.index, "ts.nc")).exists():
        raise IncompleteOutputError(f"segment {seg.index}: dumps pruned and no "
                                    "time series")


def _incomplete(err: Exception, run_dir: Path, need: int = 0) -> str:
    """What an incomplete output says: its file and what is wrong, led by the full disk
    where less than ``need`` bytes (what the segment before wrote) are free on it, else
    asking whether its writer was killed (unless the message says so already)."""
    text = str(err)
    if "the disk holding" in text:
        return text
    disk = files.full_disk(run_dir, need)
    if disk is not None:
        return f"{disk}; {text}"
    return text if "killed" in text else f"{text} (a killed writer?)"


def _first_unverified(scene: Scene, run_dir: Path, state: RunState) -> int | None:
    """Index in ``state.segments`` of the first segment whose outputs fail verification."""
    for i, seg in enumerate(state.segments):
        last = i == len(state.segments) - 1
        restart = run_dir / segment_file(seg.index, "restart")
        try:
            if seg.kept == "all":
                _verify_segment(scene, run_dir, run_dir / seg.atom_dump,
                                run_dir / seg.contact_dump, restart if last else None,
                                seg.steps)
            else:
                _verify_pruned(scene, run_dir, seg)
                if last:
                    verify.check_restart_readable(restart)
        except (IncompleteOutputError, OSError):
            return i
    return None


# ---- one run -------------------------------------------------------------------------------
@dataclass
class _Run:
    """What the stages of one :func:`simulate` call share: the scene, its directory, its
    state and how it reports."""

    scene: Scene
    run_dir: Path
    scene_name: str
    log: Callable[[str], None]
    controller: Controller
    state: RunState
    info: dict[str, Any]
    progress: Progress
    watchdog: Watchdog
    reset_timestep: bool = False
    last_save: float = field(default_factory=time.monotonic)

    @property
    def label(self) -> str:
        return self.scene_name or self.run_dir.name

    def say(self, text: str) -> None:
        self.log(f"[{self.label}] {text}")

    def save(self) -> None:
        """Add the wall time since the last save to the state, and write it atomically."""
        now = time.monotonic()
        self.state.wall_seconds += now - self.last_save
        self.last_save = now
        atomic_write_text(self.run_dir / "state.json", self.state.to_json())

    def decide(self) -> Action:
        return self.controller.after_segment(self.scene, self.run_dir, self.state)


def _resume(scene: Scene, run_dir: Path, scene_name: str,
            log: Callable[[str], None]) -> tuple[RunState, dict[str, Any], bool]:
    """(state, bed info, whether segments were dropped) of the run directory as found: its
    verified segments kept, the first unverified one and those after it deleted (or the
    whole directory, when the restart before them is gone)."""
    label = scene_name or run_dir.name
    info = _prepare(scene, run_dir, scene_name)
    state = RunState.load(run_dir / "state.json")
    bad = _first_unverified(scene, run_dir, state) if state.segments else None
    if bad is None:
        return state, info, False
    seg = state.segments[bad]
    prev = run_dir / (segment_file(seg.index - 1, "restart") if bad else SETTLED_RESTART)
    if not prev.exists():
        log(f"[{label}] segment {seg.index} is recorded as finished but its outputs "
            f"are incomplete and the restart before it is gone: starting afresh")
        shutil.rmtree(run_dir)
        return RunState(), _prepare(scene, run_dir, scene_name), False
    log(f"[{label}] segment {seg.index} is recorded as finished but its outputs "
        f"are incomplete: redoing it and the segments after it")
    for later in state.segments[bad:]:
        for path in segment_files(run_dir, later.index):
            path.unlink(missing_ok=True)
    state.segments = state.segments[:bad]
    return state, info, True


def _segments_to_redecide(run: _Run, redecide: bool) -> list[Segment]:
    """The finished segments the controller decides again one by one (all of them when
    segments were dropped or the controller's settings changed), taken out of the state."""
    state, settings = run.state, controller_settings(run.controller)
    reuse: list[Segment] = []
    if state.segments and (redecide or state.controller != settings):
        if not redecide:
            run.say(f"the run's segments were decided under other settings "
                    f"({state.controller} -> {settings}): deciding them again")
        reuse, state.segments = state.segments, []
        state.averaging_since, state.verdict = None, {}
    state.controller = settings
    return reuse


def _settle(run: _Run, restart_from: str | Path | None) -> None:
    """Settle and tilt a fresh pile, or take ``restart_from``, into ``settled.restart``."""
    scene, run_dir, state = run.scene, run.run_dir, run.state
    if restart_from is not None:
        with replacing(run_dir / SETTLED_RESTART) as part:  # whole and verified
            shutil.copyfile(restart_from, part)
            verify.check_restart_header(part)
        state.t_settled = 0.0
    else:
        target = scene.preparation_steps()
        run.progress.start("settle and tilt", 0.0, target * scene.dt)
        with replacing(run_dir / SETTLED_RESTART) as part:  # whole and read back
            settle = (run_dir / "settle.in").read_text().replace(SETTLED_RESTART, part.name)
            (run_dir / "settle.run.in").write_text(settle)
            liggghts_run.run("settle.run.in", run_dir, run_dir / "settle.log",
                             ranks=scene.mpi_ranks, on_line=run.watchdog)
            try:
                verify.check_restart_readable(part)
            except IncompleteOutputError as err:
                raise IncompleteOutputError(f"{_incomplete(err, run_dir)}: the pile is "
                                            "settled again by a rerun") from None
        state.t_settled = target * scene.dt
    state.settled = True
    run.save()


def _run_segments(run: _Run, reuse: list[Segment], restart_from: str | Path | None,
                  delete_above: float | None) -> Action:
    """Segments until the controller is done or gives up; return its last action.

    A segment of ``reuse`` (run before) is taken instead of running it again.
    """
    state = run.state
    action: Action = "continue"
    if state.segments:
        action = run.decide()
    while action in ("continue", "average"):
        # the limit is on the transient: a run found steady at the limit is still averaged
        if action == "continue" and state.averaging_since is None and \
                state.t_now - state.t_settled >= run.scene.timing.max_time - 1e-9:
            return "give_up"
        if action == "average" and state.averaging_since is None:
            state.averaging_since = len(state.segments) + 1
        phase = "average" if state.averaging_since is not None else "transient"
        if reuse:  # a segment run before, decided again under the current settings
            seg = reuse.pop(0)
            seg.phase = phase
            state.segments.append(seg)
            run.save()
        else:
            k = len(state.segments) + 1
            first_probe = k == 1 and restart_from is not None
            state.segments.append(_run_segment(run, k, phase,
                                               delete_above if first_probe else None))
            old = run.run_dir / segment_file(k - 2, "restart") if k > 2 else None
            if old is not None and old.exists():
                old.unlink()  # keep the last two restarts only
            run.save()
            run.say(f"segment {k} done: t = {state.t_now:.3f} s simulated, "
                    f"{state.wall_seconds:.1f} s wall in total")
        action = run.decide()
    return action


def _run_segment(run: _Run, k: int, phase: str, delete_above: float | None) -> Segment:
    """Run segment ``k`` from the restart before it, verify its outputs (running it once
    more if they are incomplete) and move them to their names; return it, not yet saved."""
    scene, run_dir, state = run.scene, run.run_dir, run.state
    seg_steps = scene.steps(scene.timing.segment_time)
    names = {"atom_dump": segment_file(k, "bin"), "contact_dump": segment_file(k, "contacts"),
             "restart_out": segment_file(k, "restart")}
    parts = {key: run_dir / in_progress(name) for key, name in names.items()}
    text = liggghts_input.segment_input(
        scene, segment=k, restart_in=segment_file(k - 1, "restart"),
        restart_out=parts["restart_out"].name, atom_dump=parts["atom_dump"].name,
        contact_dump=parts["contact_dump"].name, segment_steps=seg_steps,
        delete_above=delete_above, scene_name=run.scene_name,
        reset_timestep=run.reset_timestep and k == 1)
    (run_dir / segment_file(k, "in")).write_text(text)
    for attempt in (1, 2):
        run.progress.start(f"segment {k} ({phase})", state.t_now,
                           state.t_settled + scene.timing.max_time + scene.timing.average_time)
        liggghts_run.run(segment_file(k, "in"), run_dir, run_dir / segment_file(k, "log"),
                         ranks=scene.mpi_ranks, on_line=run.watchdog)
        try:
            _verify_segment(scene, run_dir, parts["atom_dump"], parts["contact_dump"],
                            parts["restart_out"], seg_steps)
            break
        except IncompleteOutputError as err:  # the disk judged before the parts go
            need = sum(p.stat().st_size for p in segment_files(run_dir, k - 1) if p.is_file())
            why = f"{_incomplete(err, run_dir, need)}: segment {k} is not counted as finished"
            for path in parts.values():
                path.unlink(missing_ok=True)
            if attempt == 2:
                raise IncompleteOutputError(f"{why}; a rerun runs it again") from None
            run.say(f"segment {k}: {why}; it is run again")
    for key in ("atom_dump", "contact_dump", "restart_out"):
        os.replace(parts[key], run_dir / names[key])
    return Segment(index=k, steps=seg_steps, t_end=state.t_now + seg_steps * scene.dt,
                   atom_dump=names["atom_dump"], contact_dump=names["contact_dump"],
                   phase=phase)


def _finish(run: _Run, action: Action, unused: list[Segment], *, keep_dumps: bool,
            reduced: bool) -> dict[str, Any]:
    """Delete the segments the decision did not use and the dumps no reducer reads, record
    the verdict and write ``manifest.json``; return the manifest."""
    scene, run_dir, state = run.scene, run.run_dir, run.state
    for seg in unused:  # run before, not needed under the current settings
        run.say(f"segment {seg.index} is not needed under the current settings: deleted")
        for path in segment_files(run_dir, seg.index):
            path.unlink(missing_ok=True)
    if reduced and any(s.kept != "all" for s in reduced_segments(scene, state)):
        raise PrunedDumpsNeeded(f"{run_dir}: the segments to average under the current "
                                "settings had their dumps pruned")
    if not keep_dumps:
        freed = prune_dumps(run_dir, scene, state, reduced=reduced)
        if freed:
            run.say(f"{freed / 1e6:.1f} MB of dumps no reducer reads deleted (their "
                    "time series kept)")
    steady = action == "done" and bool(state.verdict.get("steady", False))
    if action == "give_up":
        reason = give_up_reason(scene, str(state.verdict.get("reason") or "no verdict"))
        state.verdict = {**state.verdict, "steady": False, "reason": reason}
    run.save()
    manifest = _manifest(run, steady)
    atomic_write_text(run_dir / "manifest.json", json.dumps(manifest, indent=1, sort_keys=True))
    return manifest


def _manifest(run: _Run, steady: bool) -> dict[str, Any]:
    """What a finished run says about itself (``manifest.json``)."""
    scene, state = run.scene, run.state
    return {
        "scene_name": run.scene_name,
        "scene": scene.to_dict(),
        "steady": steady,
        "verdict": state.verdict,
        "n_bed": run.info["n_bed"],
        "bed_coverage": run.info["bed_coverage"],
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


def _simulate(scene: Scene, run_dir: Path, *, controller: Controller, scene_name: str,
              log: Callable[[str], None], restart_from: str | Path | None,
              delete_above: float | None, progress_every: float,
              keep_dumps: bool, reduced: bool, reset_timestep: bool) -> dict[str, Any]:
    state, info, redecide = _resume(scene, run_dir, scene_name, log)
    progress = Progress(scene_name or run_dir.name, log, scene, every=progress_every)
    run = _Run(scene=scene, run_dir=run_dir, scene_name=scene_name, log=log,
               controller=controller, state=state, info=info, progress=progress,
               watchdog=Watchdog(scene, progress), reset_timestep=reset_timestep)
    reuse = _segments_to_redecide(run, redecide)
    requested = scene.timing.dt
    if abs(scene.dt - requested) > 1e-12 * requested:
        run.say(f"time step lowered from the requested {requested:.6g} s to "
                f"{scene.dt:.6g} s so that the vibration period {scene.vibration.period:.6g} s "
                f"is exactly {scene.steps_per_period} steps")
    if state.segments or reuse:
        last = (state.segments or reuse)[-1]
        run.say(f"resuming after segment {last.index} (t = {last.t_end:.3f} s)")
    if not state.settled:
        _settle(run, restart_from)
    action = _run_segments(run, reuse, restart_from, delete_above)
    return _finish(run, action, reuse, keep_dumps=keep_dumps, reduced=reduced)
