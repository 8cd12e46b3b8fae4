"""What a run directory holds: its segments, its state journal, its lock and its file names.

A run directory holds ``scene.json`` (what is simulated), the LIGGGHTS inputs and logs, one
atom dump and one contact dump per segment, the restart of the last finished segment and
``state.json`` (what is finished, a :class:`RunState`). Every segment file is named by
:func:`segment_file`, and only there. One process writes a run directory at a time
(:func:`run_lock`).
"""

from __future__ import annotations

import errno
import fcntl
import json
import math
import os
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import xarray as xr

from granflow.core import provenance
from granflow.core.atomic import replacing
from granflow.engine import dump, verify
from granflow.model.scene import BED_TYPE, Scene
from granflow.reduce import profiles

#: the restart a run's first segment starts from (the settled and tilted pile)
SETTLED_RESTART = "settled.restart"
#: the files a segment writes, by suffix: atom dump, contact dump, time series, restart,
#: LIGGGHTS input and log
SEGMENT_SUFFIXES = ("bin", "contacts", "ts.nc", "mobile.json", "restart", "in", "log")
_PREFIX = "seg"


def segment_file(index: int, suffix: str) -> str:
    """The name of segment ``index``'s file ``suffix`` (one of :data:`SEGMENT_SUFFIXES`):
    ``seg0003.bin``. The restart of segment 0 is the settled pile, :data:`SETTLED_RESTART`."""
    if suffix not in SEGMENT_SUFFIXES:
        raise ValueError(f"suffix = {suffix!r}: allowed: {SEGMENT_SUFFIXES}")
    if index == 0 and suffix == "restart":
        return SETTLED_RESTART
    if index < 1:
        raise ValueError(f"segment index = {index!r}: must be >= 1")
    return f"{_PREFIX}{index:04d}.{suffix}"


def segment_files(run_dir: Path, index: int) -> list[Path]:
    """Every file segment ``index`` may have written in ``run_dir``; "segment 0" is the
    settle, whose one file a segment starts from is :data:`SETTLED_RESTART`."""
    if index == 0:
        return [run_dir / SETTLED_RESTART]
    return [run_dir / segment_file(index, suffix) for suffix in SEGMENT_SUFFIXES]


def restart_files(run_dir: Path) -> list[Path]:
    """The restarts in ``run_dir``: the settled pile's and every segment's."""
    return [run_dir / SETTLED_RESTART, *run_dir.glob(f"{_PREFIX}*.restart")]


def in_progress(name: str) -> str:
    """The in-progress name of a segment output: ``.part`` before the suffix LIGGGHTS reads
    its format from (``seg0001.part.bin`` stays binary), else appended."""
    stem, dot, ext = name.rpartition(".")
    return f"{stem}.part.bin" if dot and ext == "bin" else name + ".part"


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


def last_segment(run_dir: str | Path) -> tuple[Path, Path]:
    """(restart, atom dump) of the last finished segment of a run (an h_stop probe, or a
    short convergence run, continues from it)."""
    run_dir = Path(run_dir)
    state = RunState.load(run_dir / "state.json")
    if not state.segments:
        raise ValueError(f"{run_dir} has no finished segment to start a probe from")
    last = state.segments[-1]
    return run_dir / segment_file(last.index, "restart"), run_dir / last.atom_dump


def run_time_series(scene: Scene, run_dir: Path, state: RunState) -> xr.Dataset:
    """Time series of the run's finished segments, each computed once from its atom dump and
    kept as ``segNNNN.ts.nc`` beside it (:func:`prune_dumps` keeps it, so that it outlives
    the segment's pruned dumps, and dies with a segment that is redone)."""
    parts: list[xr.Dataset] = []
    for seg in state.segments:
        path = run_dir / segment_file(seg.index, "ts.nc")
        if path.exists():
            with xr.open_dataset(path, **provenance.READ_TIMES) as cached:
                parts.append(cached.load())
            continue
        verify.check_finite(run_dir / seg.atom_dump,
                            run_dir / segment_file(seg.index, "log"))
        ts = profiles.time_series([run_dir / seg.atom_dump], z0=scene.bed_top, dt=scene.dt,
                                  bed_type=BED_TYPE, d=scene.d,
                                  density=scene.material.density)
        provenance.write_dataset(ts, path)
        parts.append(ts)
    if not parts:
        raise ValueError(f"no finished segment in {run_dir}")
    ts = xr.concat(parts, dim="time", combine_attrs="override") if len(parts) > 1 else parts[0]
    return ts.drop_duplicates("time")


def probe_height_over_d(scene: Scene, run_dir: Path, window: float) -> float:
    """Free-surface height h/d above the bed top, averaged over the run's last ``window`` s
    (0 when no bead lies above the bed: the half bin of the profile may put it just below)."""
    ts = run_time_series(scene, run_dir, RunState.load(run_dir / "state.json"))
    t_end = float(ts["time"].values[-1])
    h = ts["free_surface"].sel(time=slice(t_end - window, None))
    return max(float(h.mean()) / scene.d, 0.0)


def reduced_segments(scene: Scene, state: RunState) -> list[Segment]:
    """The segments whose dumps the depth profiles average: the averaging segments, or, for
    a run that gave up unsteady, those of its last ``timing.average_time``."""
    chosen = [s for s in state.segments if s.phase == "average"]
    if not chosen and state.segments:
        n = max(1, math.ceil(scene.timing.average_time / scene.timing.segment_time - 1e-9))
        chosen = state.segments[-n:]
    return chosen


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
        has_series = (run_dir / segment_file(seg.index, "ts.nc")).exists()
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
        last_restart = segment_file(state.segments[-1].index, "restart")
        for path in restart_files(run_dir):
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
    with replacing(path, tmp=path.with_name(in_progress(path.name))) as part:
        part.write_bytes(dump.binary_snapshot(snap.timestep,
                                              {k: snap[k] for k in snap.columns}, snap.box))
    return size - path.stat().st_size
