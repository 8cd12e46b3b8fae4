"""Verify that a segment's outputs are complete before the segment counts as finished.

LIGGGHTS does not notice a failed write: on a full disk it drops the output, exits 0 and
prints no ``ERROR``. A segment is therefore finished only once its outputs are checked:

* every snapshot of the atom and contact dumps is whole (a full header, as many data lines as
  the header says, every data line with as many numbers as the column header names, the file
  ending in a newline), and the dump holds exactly the snapshots the segment must write, at
  the expected timesteps (text dumps; a LIGGGHTS binary dump is walked record by record);
* the restart is non-empty, starts like a LIGGGHTS restart, and LIGGGHTS reads it back with
  all its atoms assigned.

A failed check raises :class:`IncompleteOutputError` naming the file and what is wrong;
:func:`granflow.run.simulate.simulate` then discards the segment and a rerun redoes it.

A complete dump may still hold a NaN or an inf (a simulation that blew up):
:func:`check_finite` raises :class:`BrokenRunError` before a reducer reads it, and
:func:`check_reduce_inputs` checks the files of ``granflow reduce``; both find the value by
one test.
"""

from __future__ import annotations

import math
import mmap
import re
import struct
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from granflow.engine import liggghts_run
from granflow.engine.dump import CONTACT_COLUMNS, REDUCED_COLUMNS, is_binary, iter_snapshots

__all__ = ["IncompleteOutputError", "check_text_dump", "check_binary_dump", "check_dump",
           "DumpCheck", "check_restart_header", "check_restart_readable", "BrokenRunError",
           "check_finite", "check_reduce_inputs"]


class IncompleteOutputError(RuntimeError):
    """An output file is truncated or unreadable; the message names it and the cause."""


def _fail(path: Path, what: str) -> None:
    raise IncompleteOutputError(f"{path}: {what}")


@dataclass(frozen=True)
class DumpCheck:
    """What a whole dump holds: its snapshots' timesteps and the rows of the last one."""

    timesteps: tuple[int, ...]
    last_rows: int


def _expected(path: Path, found: list[int], steps: int | None, every: int | None) -> None:
    """The snapshots of a run of ``steps`` steps dumped every ``every``: ``steps // every
    + 1`` of them, ``every`` apart (the run's first step is dumped too)."""
    if steps is None or every is None:
        return
    want = steps // every + 1
    gaps = set(np.diff(found).tolist())
    if len(found) != want or (gaps and gaps != {every}):
        _fail(path, f"{len(found)} snapshot(s) at timesteps {found[0]}..{found[-1]}, expected "
                    f"{want} every {every} steps over a run of {steps} steps")


#: bytes of a text dump scanned at a time (the scan holds ~20 bytes per line besides)
_CHUNK = 1 << 24


def _line_tokens(mm: mmap.mmap, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(start, end, numbers) of every line of a newline-terminated file, chunk by chunk."""
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    pos = 0
    while pos < size:
        stop = size
        if pos + _CHUNK < size:  # end the chunk on a line end
            nl = mm.rfind(b"\n", pos, pos + _CHUNK)
            stop = (nl if nl >= pos else mm.find(b"\n", pos + _CHUNK)) + 1
        raw = np.frombuffer(mm, dtype=np.uint8, count=stop - pos, offset=pos)
        blank = (raw == 32) | (raw == 9) | (raw == 10) | (raw == 13)
        ends = np.flatnonzero(raw == 10)
        starts = np.concatenate(([0], ends[:-1] + 1))
        prev_blank = np.empty_like(blank)
        prev_blank[0] = True
        prev_blank[1:] = blank[:-1]
        # numbers per line: starts of non-blank runs between line starts
        token_start = np.flatnonzero(~blank & prev_blank)
        tokens = np.diff(np.searchsorted(token_start, np.concatenate((starts, [stop - pos]))))
        parts.append((starts + pos, ends + pos, tokens.astype(np.int32)))
        del raw, blank, prev_blank  # the map cannot close while a view of it lives
        pos = stop
    return tuple(np.concatenate([p[j] for p in parts]) for j in range(3))  # type: ignore


def check_text_dump(path: str | Path, steps: int | None = None,
                    every: int | None = None) -> DumpCheck:
    """Check a LIGGGHTS text dump (``dump custom`` or ``dump local``) and return what it holds.

    Parameters
    ----------
    path : path
        The dump file.
    steps, every : int, optional
        The dump must hold a run of ``steps`` steps dumped every ``every`` steps.

    Raises
    ------
    IncompleteOutputError
        A snapshot is cut or malformed, the file does not end in a newline, or the
        snapshots are not those of ``steps`` and ``every``.
    """
    path = Path(path)
    size = path.stat().st_size
    if size == 0:
        _fail(path, "empty file")
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mm:
        if mm[size - 1] != 10:
            if not mm[:].strip():
                _fail(path, "no snapshot (the file is blank)")
            _fail(path, "the last line is cut (no final newline)")
        starts, ends, tokens = _line_tokens(mm, size)
        if not tokens.any():
            _fail(path, "no snapshot (the file is blank)")
        line = lambda i: bytes(mm[starts[i]:ends[i]]).strip()  # noqa: E731
        found: list[int] = []
        n = 0
        i, n_lines = 0, len(starts)
        while i < n_lines:
            if tokens[i] == 0:
                i += 1
                continue
            if i + 9 > n_lines or line(i) != b"ITEM: TIMESTEP":
                _fail(path, f"line {i + 1}: a cut or malformed snapshot header")
            try:
                found.append(int(line(i + 1)))
                n = int(line(i + 3))
            except ValueError:
                _fail(path, f"line {i + 2}: a malformed snapshot header")
            head = line(i + 8)
            if not head.startswith(b"ITEM:") or n < 0:
                _fail(path, f"line {i + 9}: a malformed snapshot header")
            ncol = len(head.split()) - 2
            lo, hi = i + 9, i + 9 + n
            if hi > n_lines:
                _fail(path, f"snapshot at timestep {found[-1]} has {n_lines - lo} of "
                            f"its {n} data lines")
            bad = np.flatnonzero(tokens[lo:hi] != ncol)
            if bad.size:
                _fail(path, f"line {lo + bad[0] + 1}: {tokens[lo + bad[0]]} numbers, "
                            f"the header names {ncol} columns")
            i = hi
    if not found:
        _fail(path, "no snapshot")
    _expected(path, found, steps, every)
    return DumpCheck(tuple(found), n)


def check_binary_dump(path: str | Path, steps: int | None = None,
                      every: int | None = None) -> DumpCheck:
    """Check a LIGGGHTS binary dump (``dump custom`` to a ``.bin`` file), as the text one.

    Each snapshot is ``bigint timestep, bigint n, int triclinic, int boundary[6], double
    box[6]`` (plus ``double tilt[3]`` if triclinic), ``int size_one, int nchunk``, then
    ``nchunk`` records of ``int m`` and ``m`` doubles, summing to ``n * size_one``.
    """
    path = Path(path)
    if path.stat().st_size == 0:
        _fail(path, "empty file")
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as data:
        return _walk_binary(path, data, steps, every)


def _walk_binary(path: Path, data: mmap.mmap, steps: int | None,
                 every: int | None) -> DumpCheck:
    pos, found, n = 0, [], 0
    head = struct.Struct("<qqi6i6d")
    try:
        while pos < len(data):
            step, n, tri, *_rest = head.unpack_from(data, pos)
            pos += head.size + (24 if tri else 0)
            size_one, nchunk = struct.unpack_from("<ii", data, pos)
            pos += 8
            if n < 0 or size_one <= 0 or nchunk < 0:
                _fail(path, f"byte {pos}: a malformed snapshot header")
            total = 0
            for _ in range(nchunk):
                (m,) = struct.unpack_from("<i", data, pos)
                pos += 4 + 8 * m
                total += m
            if pos > len(data) or total != n * size_one:
                _fail(path, f"snapshot at timestep {step} is cut ({len(data)} bytes)")
            found.append(int(step))
    except struct.error:
        _fail(path, f"cut at byte {len(data)} inside a snapshot header")
    _expected(path, found, steps, every)
    return DumpCheck(tuple(found), n)


def check_dump(path: str | Path, steps: int | None = None,
               every: int | None = None) -> DumpCheck:
    """:func:`check_binary_dump` for a ``.bin`` file, else :func:`check_text_dump`."""
    if str(path).endswith(".bin"):
        return check_binary_dump(path, steps, every)
    return check_text_dump(path, steps, every)


def check_restart_header(path: str | Path) -> None:
    """A restart is non-empty and starts with its version record (``int 0, int len,
    'Version LIGGGHTS...'``)."""
    path = Path(path)
    if not path.exists():
        _fail(path, "missing")
    with open(path, "rb") as fh:
        head = fh.read(64)
    if not head:
        _fail(path, "empty restart file")
    if len(head) < 16 or head[:4] != b"\0\0\0\0" or b"Version" not in head:
        _fail(path, "does not start like a LIGGGHTS restart file")


#: the smallest input that reads a restart back; LIGGGHTS then checks every atom is assigned
_READBACK = """atom_style granular
atom_modify map array
boundary p p fm
newton off
communicate single vel yes
read_restart {restart}
"""


def check_restart_readable(path: str | Path, n_atoms: int | None = None) -> int:
    """Read the restart back with LIGGGHTS; return its atom count.

    Raises :class:`IncompleteOutputError` if LIGGGHTS cannot read it (a cut restart ends in
    "Did not assign all atoms correctly") or it holds other than ``n_atoms`` atoms.
    """

    path = Path(path).resolve()
    check_restart_header(path)
    # the check's input and log live elsewhere: the run's own disk may be the full one
    with tempfile.TemporaryDirectory(prefix="granflow-restart-check-") as tmp:
        check_in = Path(tmp) / "check.in"
        check_in.write_text(_READBACK.format(restart=path))
        try:
            text = liggghts_run.run(check_in, path.parent, Path(tmp) / "check.log")
        except liggghts_run.LiggghtsError as err:
            _fail(path, f"LIGGGHTS cannot read it back ({str(err).split('; see')[0]})")
    m = re.search(r"^\s*(\d+) atoms\s*$", text, re.MULTILINE)
    if m is None:
        _fail(path, "LIGGGHTS read it back without reporting its atoms")
    got = int(m.group(1))
    if n_atoms is not None and got != n_atoms:
        _fail(path, f"holds {got} atoms, expected {n_atoms}")
    return got


# ---- the inputs of ``granflow reduce`` -------------------------------------------------------
#: most z bins a reduction may allocate (a stray bead at z = 1e9 m must not ask for TiB)
MAX_BINS = 100_000


def _first_non_finite(snap) -> tuple[str, int, float] | None:
    """(column, row index, value) of the first NaN or inf of a snapshot, or None."""
    for name, col in snap.columns.items():
        bad = np.flatnonzero(~np.isfinite(col))
        if bad.size:
            return name, int(bad[0]), float(col[bad[0]])
    return None


def _require_finite(path, snap, row_name: str) -> None:
    """Raise ValueError naming the file, timestep, row and column of a non-finite value."""
    bad = _first_non_finite(snap)
    if bad is not None:
        name, row, value = bad
        raise ValueError(f"{path}: snapshot at timestep {snap.timestep}, {row_name} "
                         f"{row + 1}: {name} = {value!r}; every value must be finite")


# ---- a run's dumps -----------------------------------------------------------------------
class BrokenRunError(RuntimeError):
    """A run's output cannot be trusted (NaN or inf in a dump); the message names the file."""


_NOT_FINITE = re.compile(rb"nan|inf", re.IGNORECASE)


def check_finite(path: str | Path, log_file: str | Path | None = None) -> None:
    """Raise :class:`BrokenRunError` if the dump ``path`` holds a NaN or an inf.

    The dump readers would average such a value away (or into every bin); a broken
    simulation must never become a plausible profile. A byte scan of a text dump, a check of
    every value of a binary one.
    """
    path = Path(path)
    if path.stat().st_size == 0:
        return
    where = f"; see {log_file}" if log_file else ""
    if is_binary(path):
        for snap in iter_snapshots([path]):
            bad = _first_non_finite(snap)
            if bad is not None:
                name, row, value = bad
                raise BrokenRunError(
                    f"non-finite value in {path}: {name} = {value!r} of atom row "
                    f"{row + 1} at timestep {snap.timestep}: the simulation blew up{where}")
        return
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mm:
        m = _NOT_FINITE.search(mm)
        if m is None:
            return
        line_no = mm[:m.start()].count(b"\n") + 1
        start = mm.rfind(b"\n", 0, m.start()) + 1
        end = mm.find(b"\n", m.end())
        line = mm[start:end if end >= 0 else len(mm)].decode(errors="replace").strip()
    raise BrokenRunError(f"non-finite value in {path} line {line_no} ({line[:120]!r}): "
                         f"the simulation blew up{where}")


def check_reduce_inputs(dumps: Sequence[str | Path], contacts: Sequence[str | Path] = (), *,
                        z0: float, width: float | None, bed_type: int | None = None,
                        max_bins: int = MAX_BINS) -> dict[str, float]:
    """Check the files of a reduction before any output is opened; return what was found.

    Every file must be a whole dump (:func:`check_dump`), every number finite, every atom
    snapshot non-empty with the columns of
    :data:`granflow.engine.dump.REDUCED_COLUMNS` (and ``type`` when
    ``bed_type`` is given), every radius > 0, and the z range over ``width`` (default: half
    the median flowing diameter) at most ``max_bins`` bins. The messages name the file.

    Returns
    -------
    dict
        ``d`` (median flowing bead diameter of the first snapshot), ``z_min``, ``z_max``.
    """

    if not dumps:
        raise ValueError("no atom dump given")
    z_min, z_max, d = math.inf, -math.inf, None
    for path in dumps:
        check_dump(path)
        for snap in iter_snapshots([path]):
            need = REDUCED_COLUMNS + (("type",) if bed_type is not None else ())
            missing = [c for c in need if c not in snap]
            if missing:
                raise ValueError(f"{path}: snapshot at timestep {snap.timestep} has no "
                                 f"column(s) {missing}; an atom dump needs {list(need)}")
            if snap.n <= 0:
                raise ValueError(f"{path}: snapshot at timestep {snap.timestep} holds "
                                 f"{snap.n} atoms; at least one is needed")
            _require_finite(path, snap, "atom row")
            _require_box(path, snap)
            r = snap["radius"]
            if (r <= 0).any():
                i = int(np.flatnonzero(r <= 0)[0])
                raise ValueError(f"{path}: snapshot at timestep {snap.timestep}, atom row "
                                 f"{i + 1}: radius = {float(r[i])!r}; a radius must be > 0 m")
            if d is None:
                flow = r if bed_type is None else r[snap["type"] != bed_type]
                if flow.size == 0:
                    raise ValueError(f"{path}: the first snapshot holds only bed atoms "
                                     f"(type {bed_type})")
                d = 2 * float(np.median(flow))
            z = snap["z"]
            z_min, z_max = min(z_min, float(z.min())), max(z_max, float(z.max()))
    assert d is not None
    w = width if width is not None else d / 2
    span = max(z_max, z0) - min(z_min, z0) + d
    if span / w > max_bins:
        raise ValueError(f"z spans {min(z_min, z0):.6g} .. {max(z_max, z0):.6g} m: "
                         f"{span / w:.3g} bins of {w:.3g} m, more than the {max_bins} "
                         "allowed (a stray bead or a tiny --width?)")
    for path in contacts:
        check_dump(path)
        for snap in iter_snapshots([path], column_names=CONTACT_COLUMNS):
            missing = [c for c in CONTACT_COLUMNS if c not in snap]
            if missing:
                raise ValueError(f"{path}: snapshot at timestep {snap.timestep} has no "
                                 f"column(s) {missing}; a contact dump needs "
                                 f"{list(CONTACT_COLUMNS)}")
            _require_finite(path, snap, "entry")
            _require_box(path, snap)
            for name in ("id1", "id2"):
                ids = snap[name]
                bad = (ids < 1) | (ids != np.round(ids))
                if bad.any():
                    i = int(np.flatnonzero(bad)[0])
                    raise ValueError(f"{path}: snapshot at timestep {snap.timestep}, entry "
                                     f"{i + 1}: {name} = {float(ids[i])!r}; an atom id is an "
                                     "integer >= 1")
    return {"d": d, "z_min": z_min, "z_max": z_max}


def _require_box(path, snap) -> None:
    """The box bounds a reducer divides by: finite, each low bound below its high bound."""
    box = np.asarray(snap.box, dtype=float)
    for axis, (lo, hi) in zip("xyz", box.tolist()):
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"{path}: snapshot at timestep {snap.timestep}: box bounds "
                             f"{axis} = {lo!r} {hi!r}; must be finite, low < high")
