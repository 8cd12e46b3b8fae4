"""Stream LIGGGHTS text dumps (``dump custom`` and ``dump local``) snapshot by snapshot.

A dump file is a sequence of snapshots, each a short header followed by one block of numbers::

    ITEM: TIMESTEP
    1000
    ITEM: NUMBER OF ATOMS          (``dump local``: ITEM: NUMBER OF ENTRIES)
    3
    ITEM: BOX BOUNDS pp pp fm
    0 0.12
    0 0.6
    0 0.05
    ITEM: ATOMS type x y z ...     (``dump local``: ITEM: ENTRIES c_cpl[1] ...)
    ...one line per atom (or per contact)...

:func:`iter_snapshots` reads such files in order and yields one :class:`Snapshot` at a time.
Each data block is parsed by ``numpy.loadtxt`` in one call (no Python loop over lines), so the
memory held is bounded by one snapshot plus a read buffer. A run split into segments
(``seg0001.dump``, ``seg0002.dump`` ...) is read as one stream: a snapshot whose timestep is not
larger than the last one yielded (the first snapshot of a restarted segment repeats the last of
the previous segment) is dropped.
"""

from __future__ import annotations

import io
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator, Sequence

import numpy as np

__all__ = ["Snapshot", "DumpFormatError", "iter_snapshots", "read_snapshots",
           "sorted_segments", "format_snapshot", "CONTACT_COLUMNS"]

#: names given to the 12 columns of ``compute pair/gran/local pos id force`` (manual order:
#: pos, vel, id, force). Verified with LIGGGHTS 3.8: ``f`` is the force acting on particle 1,
#: and ``x2 y2 z2`` is the *wrapped* position of particle 2 even when the contact crosses a
#: periodic boundary (then ``periodic`` is 1), so callers must take the minimum image.
CONTACT_COLUMNS = ("x1", "y1", "z1", "x2", "y2", "z2", "id1", "id2", "periodic",
                   "fx", "fy", "fz")

_READ_SIZE = 1 << 24  # bytes read from disk at a time


class DumpFormatError(ValueError):
    """A dump file does not follow the LAMMPS/LIGGGHTS text format; the message says where."""


@dataclass
class Snapshot:
    """One snapshot of a dump file.

    Attributes
    ----------
    timestep : int
        The ``ITEM: TIMESTEP`` value.
    box : numpy.ndarray
        Box bounds, shape (3, 2): ``[[xlo, xhi], [ylo, yhi], [zlo, zhi]]`` (m).
    boundary : tuple of str
        Boundary flags of the ``BOX BOUNDS`` line, e.g. ``("pp", "pp", "fm")``.
    columns : dict of str to numpy.ndarray
        One 1-D float array per column, named as in the ``ITEM: ATOMS`` / ``ITEM: ENTRIES``
        header (or by ``column_names`` given to :func:`iter_snapshots`).
    kind : str
        ``"atoms"`` for ``dump custom``, ``"entries"`` for ``dump local``.
    source : str
        The file the snapshot was read from.
    """

    timestep: int
    box: np.ndarray
    boundary: tuple[str, ...]
    columns: dict[str, np.ndarray] = field(repr=False)
    kind: str = "atoms"
    source: str = ""

    @property
    def n(self) -> int:
        """Number of rows (atoms or local entries)."""
        for v in self.columns.values():
            return len(v)
        return 0

    @property
    def lengths(self) -> np.ndarray:
        """Box edge lengths ``(Lx, Ly, Lz)`` (m)."""
        return self.box[:, 1] - self.box[:, 0]

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.columns[name]
        except KeyError:
            raise KeyError(f"column {name!r} not in {self.source or 'snapshot'}; "
                           f"columns are {sorted(self.columns)}") from None

    def __contains__(self, name: str) -> bool:
        return name in self.columns


class _Reader:
    """Buffered binary reader giving header lines and blocks of whole lines."""

    def __init__(self, fh):
        self._fh = fh
        self._buf = b""
        self._pos = 0
        self.line_no = 0

    def _fill(self) -> bool:
        chunk = self._fh.read(_READ_SIZE)
        if not chunk:
            return False
        self._buf = self._buf[self._pos:] + chunk
        self._pos = 0
        return True

    def readline(self) -> bytes | None:
        """Next line without its newline, or None at end of file."""
        while True:
            i = self._buf.find(b"\n", self._pos)
            if i >= 0:
                line = self._buf[self._pos:i]
                self._pos = i + 1
                self.line_no += 1
                return line
            if not self._fill():
                line = self._buf[self._pos:]
                self._pos = len(self._buf)
                if not line:
                    return None
                self.line_no += 1
                return line

    def read_lines(self, n: int) -> bytes:
        """Return exactly ``n`` lines (joined, newline-terminated bytes)."""
        parts = []
        need = n
        while need > 0:
            buf, pos = self._buf, self._pos
            have = buf.count(b"\n", pos)
            if have >= need:
                if need == have:
                    end = buf.rfind(b"\n", pos) + 1
                else:
                    arr = np.frombuffer(memoryview(buf)[pos:], dtype=np.uint8)
                    end = pos + int(np.flatnonzero(arr == 10)[need - 1]) + 1
                parts.append(buf[pos:end])
                self._pos = end
                self.line_no += need
                need = 0
            else:
                parts.append(buf[pos:])
                self.line_no += have
                need -= have
                self._buf, self._pos = b"", 0
                if not self._fill():
                    tail = b"".join(parts)
                    if tail.strip() and not tail.endswith(b"\n") and need == 1:
                        self.line_no += 1
                        return tail + b"\n"
                    raise DumpFormatError(f"file ends {need} lines short of a data block")
        return b"".join(parts)


def _expect(line: bytes | None, prefix: bytes, where: str) -> bytes:
    if line is None:
        raise DumpFormatError(f"{where}: file ends inside a snapshot header")
    s = line.strip()
    if not s.startswith(prefix):
        raise DumpFormatError(f"{where}: expected {prefix.decode()!r}, found {s[:60]!r}")
    return s[len(prefix):].strip()


def _read_one(r: _Reader, path: str, column_names: Sequence[str] | None,
              skip: bool) -> Snapshot | None | bool:
    """Read one snapshot; False at end of file; None if ``skip`` (data not parsed)."""
    line = r.readline()
    while line is not None and line.strip() == b"":
        line = r.readline()
    if line is None:
        return False
    where = lambda: f"{path}:{r.line_no}"  # noqa: E731
    _expect(line, b"ITEM: TIMESTEP", where())
    try:
        timestep = int(r.readline().split()[0])
        head = _expect(r.readline(), b"ITEM: NUMBER OF", where())
        kind = "entries" if head.startswith(b"ENTRIES") else "atoms"
        n = int(r.readline().split()[0])
        bb = _expect(r.readline(), b"ITEM: BOX BOUNDS", where()).decode().split()
        box = np.array([[float(v) for v in r.readline().split()[:2]] for _ in range(3)])
        names = _expect(r.readline(), b"ITEM:", where()).decode().split()[1:]
    except (IndexError, ValueError, AttributeError) as exc:
        raise DumpFormatError(f"{where()}: malformed snapshot header ({exc})") from None
    if column_names is not None:
        names = list(column_names)
    block = r.read_lines(n) if n > 0 else b""
    if skip:
        return None
    if n > 0:
        data = np.loadtxt(io.BytesIO(block), dtype=float, ndmin=2)
        if data.shape != (n, len(names)):
            raise DumpFormatError(f"{where()}: data block is {data.shape}, header says "
                                  f"{n} rows of {len(names)} columns {names}")
    else:
        data = np.empty((0, len(names)))
    cols = {name: np.ascontiguousarray(data[:, j]) for j, name in enumerate(names)}
    return Snapshot(timestep=timestep, box=box, boundary=tuple(bb), columns=cols, kind=kind,
                    source=path)


def iter_snapshots(files: str | os.PathLike | Iterable[str | os.PathLike], *,
                   column_names: Sequence[str] | None = None,
                   every: int = 1) -> Iterator[Snapshot]:
    """Yield the snapshots of one or several dump files, in order, one at a time.

    Parameters
    ----------
    files : path or iterable of paths
        Dump files (``dump custom`` or ``dump local`` text format), read in the given order
        as one stream (segments of one run).
    column_names : sequence of str, optional
        Names to give the columns instead of those in the ``ITEM: ATOMS``/``ITEM: ENTRIES``
        header, e.g. :data:`CONTACT_COLUMNS` for a ``pair/gran/local pos id force`` dump.
    every : int, default 1
        Keep only every ``every``-th snapshot (skipped ones are not parsed).

    Yields
    ------
    Snapshot
        Snapshots with strictly increasing timestep: one whose timestep equals the last one
        yielded (segment restart) is dropped silently, a decreasing one with a warning.
    """
    if isinstance(files, (str, os.PathLike)):
        files = [files]
    last: int | None = None
    count = 0
    for path in files:
        path = str(path)
        with open(path, "rb") as fh:
            r = _Reader(fh)
            while True:
                snap = _read_one(r, path, column_names, skip=(count % every) != 0)
                if snap is False:
                    break
                count += 1
                if snap is None:
                    continue
                if last is not None and snap.timestep <= last:
                    if snap.timestep < last:
                        warnings.warn(f"{path}: timestep {snap.timestep} after {last}; "
                                      "snapshot dropped", stacklevel=2)
                    continue
                last = snap.timestep
                yield snap


def read_snapshots(files, **kwargs) -> list[Snapshot]:
    """All snapshots of :func:`iter_snapshots` as a list (for small files and tests)."""
    return list(iter_snapshots(files, **kwargs))


def sorted_segments(directory: str | os.PathLike, pattern: str) -> list[Path]:
    """Segment files in ``directory`` matching ``pattern`` (e.g. ``"seg*.dump"``), sorted."""
    return sorted(Path(directory).glob(pattern))


def format_snapshot(timestep: int, columns: dict[str, np.ndarray], box, *,
                    local: bool = False, boundary: str = "pp pp fm", fmt: str = "%.9g") -> str:
    """One snapshot in LIGGGHTS text dump format (for tests, benchmarks and fixtures).

    Parameters
    ----------
    timestep : int
        Timestep written in ``ITEM: TIMESTEP``.
    columns : dict of str to array
        Columns in the order to write them; all of the same length.
    box : array_like, shape (3, 2)
        Box bounds (m).
    local : bool, default False
        Write a ``dump local`` snapshot (``NUMBER OF ENTRIES``/``ENTRIES``) instead of atoms.
    boundary : str
        Boundary flags of the ``BOX BOUNDS`` line.
    fmt : str
        ``numpy.savetxt`` number format.

    Returns
    -------
    str
        The snapshot text, newline-terminated.
    """
    names = list(columns)
    data = np.column_stack([np.asarray(columns[k], float) for k in names]) if names else \
        np.empty((0, 0))
    n = data.shape[0]
    what = ("ENTRIES", "ENTRIES") if local else ("ATOMS", "ATOMS")
    box = np.asarray(box, float)
    head = (f"ITEM: TIMESTEP\n{int(timestep)}\nITEM: NUMBER OF {what[0]}\n{n}\n"
            f"ITEM: BOX BOUNDS {boundary}\n"
            + "".join(f"{lo:.16g} {hi:.16g}\n" for lo, hi in box)
            + f"ITEM: {what[1]} " + " ".join(names) + "\n")
    buf = io.StringIO()
    if n:
        np.savetxt(buf, data, fmt=fmt)
    return head + buf.getvalue()
