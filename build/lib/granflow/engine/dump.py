"""Stream LIGGGHTS dumps (``dump custom`` text or binary, ``dump local`` text) snapshot by snapshot.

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

A file whose name ends in ``.bin`` is LIGGGHTS' binary ``dump custom`` (what the scenes write:
8 bytes a value, no text to parse), each snapshot::

    int64 timestep, int64 n, int32 triclinic, int32 boundary[6], float64 box[6]
    (float64 tilt[3] if triclinic), int32 size_one, int32 nchunk,
    nchunk x (int32 m, float64 values[m])          (the m sum to n * size_one)

It carries no column names: they are ``column_names`` if given, else :data:`ATOM_COLUMNS`
(the columns the scenes dump) when ``size_one`` matches, :data:`ATOM_COLUMNS_NO_ID` for the
dumps of runs made before the ids were dumped, else an error.
"""

from __future__ import annotations

import io
import os
import warnings
from dataclasses import dataclass, field
from typing import Iterable, Iterator, Sequence

import numpy as np

from granflow.core.files import require_readable

__all__ = ["Snapshot", "DumpFormatError", "iter_snapshots", "read_snapshots",
           "format_snapshot", "binary_snapshot", "CONTACT_COLUMNS",
           "ATOM_COLUMNS", "ATOM_COLUMNS_NO_ID", "REDUCED_COLUMNS"]

#: columns of an atom dump the depth profiles need (:mod:`granflow.reduce.profiles`)
REDUCED_COLUMNS = ("x", "y", "z", "vx", "vy", "vz", "radius")
#: columns of the scenes' atom dumps, in order (``segment.in`` dumps these): the atom id
#: (LIGGGHTS' own, stable over a run: OVITO and LPP track beads by it), the atom type and
#: what the reducers read
ATOM_COLUMNS = ("id", "type") + REDUCED_COLUMNS
#: the atom dumps of runs made before the ids were dumped (read by their 8 columns)
ATOM_COLUMNS_NO_ID = ATOM_COLUMNS[1:]
_BOUNDARY = {0: "p", 1: "f", 2: "s", 3: "m"}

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


def _unique_names(names: Sequence[str], where: str) -> None:
    """Refuse a column header that names a column twice: a reader would keep one of the two
    silently (``z`` twice gave the last one, and a wrong packing fraction)."""
    twice = sorted({n for n in names if list(names).count(n) > 1})
    if twice:
        raise DumpFormatError(f"{where}: column(s) {', '.join(twice)} named twice in the "
                              f"header {' '.join(names)}")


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
    _unique_names(names, where())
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


def _iter_text(path: str, column_names: Sequence[str] | None, every: int,
               count0: int) -> Iterator[Snapshot | None]:
    """Snapshots of a text dump (None for those skipped by ``every``), one in memory."""
    with open(path, "rb") as fh:
        r, count = _Reader(fh), count0
        while (snap := _read_one(r, path, column_names, skip=(count % every) != 0)) \
                is not False:
            count += 1
            yield snap


def is_binary(path: str | os.PathLike) -> bool:
    """True for a LIGGGHTS binary dump (the name ends in ``.bin``)."""
    return str(path).endswith(".bin")


_BIN_HEAD = np.dtype([("timestep", "<i8"), ("n", "<i8"), ("triclinic", "<i4"),
                      ("boundary", "<i4", (6,)), ("box", "<f8", (6,))])


def _iter_binary(path: str, column_names: Sequence[str] | None, every: int,
                 count0: int) -> Iterator[Snapshot | None]:
    """Snapshots of a binary dump (None for those skipped by ``every``), one in memory."""
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        yield from _read_binary(fh, path, size, column_names, every, count0)


def _read_binary(fh, path: str, size: int, column_names: Sequence[str] | None, every: int,
                 count0: int) -> Iterator[Snapshot | None]:
    pos, count = 0, count0

    def take(nbytes: int, what: str) -> bytes:
        nonlocal pos
        data = fh.read(nbytes)
        if len(data) != nbytes:
            raise DumpFormatError(f"{path}: cut inside {what} at byte {pos}")
        pos += nbytes
        return data

    while pos < size:
        head = np.frombuffer(take(_BIN_HEAD.itemsize, "a snapshot header"), _BIN_HEAD)[0]
        if head["triclinic"]:
            take(24, "a snapshot header")
        size_one, nchunk = np.frombuffer(take(8, "a snapshot header"), "<i4")
        n = int(head["n"])
        if n < 0 or size_one <= 0 or nchunk < 0:
            raise DumpFormatError(f"{path}: malformed snapshot header before byte {pos}")
        names = list(column_names) if column_names is not None else next(
            (list(c) for c in (ATOM_COLUMNS, ATOM_COLUMNS_NO_ID) if len(c) == size_one), None)
        if names is None or len(names) != size_one:
            raise DumpFormatError(
                f"{path}: binary snapshots of {size_one} columns; give column_names "
                f"(granflow's atom dumps have the {len(ATOM_COLUMNS)} {ATOM_COLUMNS}, "
                f"before the ids the {len(ATOM_COLUMNS_NO_ID)} without id)")
        _unique_names(names, path)
        skip = (count % every) != 0
        count += 1
        chunks = []
        for _ in range(int(nchunk)):
            if pos + 4 > size:
                raise DumpFormatError(f"{path}: cut inside timestep {int(head['timestep'])}")
            m = int(np.frombuffer(take(4, "a record length"), "<i4")[0])
            if m < 0 or pos + 8 * m > size:
                raise DumpFormatError(f"{path}: snapshot at timestep "
                                      f"{int(head['timestep'])} is cut (file of {size} bytes)")
            if skip:
                fh.seek(8 * m, os.SEEK_CUR)
                pos += 8 * m
            else:
                chunks.append(np.frombuffer(take(8 * m, "a record"), "<f8"))
        if skip:
            yield None
            continue
        data = np.concatenate(chunks) if chunks else np.empty(0)
        if data.size != n * size_one:
            raise DumpFormatError(f"{path}: snapshot at timestep {int(head['timestep'])} "
                                  f"holds {data.size} values, the header says {n} x {size_one}")
        data = data.reshape(n, size_one)
        b = head["boundary"]
        boundary = tuple(_BOUNDARY.get(int(b[2 * k]), "?") + _BOUNDARY.get(int(b[2 * k + 1]), "?")
                         for k in range(3))
        yield Snapshot(timestep=int(head["timestep"]), box=np.array(head["box"]).reshape(3, 2),
                       boundary=boundary,
                       columns={name: np.ascontiguousarray(data[:, j])
                                for j, name in enumerate(names)},
                       kind="atoms", source=path)


def iter_snapshots(files: str | os.PathLike | Iterable[str | os.PathLike], *,
                   column_names: Sequence[str] | None = None,
                   every: int = 1) -> Iterator[Snapshot]:
    """Yield the snapshots of one or several dump files, in order, one at a time.

    Parameters
    ----------
    files : path or iterable of paths
        Dump files (``dump custom`` or ``dump local`` text format, or binary ``dump custom``
        named ``*.bin``), read in the given order as one stream (segments of one run).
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
        path = str(require_readable(path))  # a named pipe would block, a directory fail late
        reader = _iter_binary if is_binary(path) else _iter_text
        for snap in reader(path, column_names, every, count):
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


def binary_snapshot(timestep: int, columns: dict[str, np.ndarray], box, *,
                    boundary: Sequence[int] = (0, 0, 0, 0, 1, 3), nchunk: int = 1) -> bytes:
    """One snapshot in LIGGGHTS' binary ``dump custom`` format (for tests and benchmarks).

    ``boundary`` holds LIGGGHTS' codes (0 p, 1 f, 2 s, 3 m) of xlo xhi ylo yhi zlo zhi;
    ``nchunk`` splits the rows into that many records, as an MPI run writes one per rank.
    """
    names = list(columns)
    data = np.column_stack([np.asarray(columns[k], "<f8") for k in names])
    n, size_one = data.shape
    head = np.zeros(1, _BIN_HEAD)
    head["timestep"], head["n"] = timestep, n
    head["boundary"] = np.asarray(boundary)
    head["box"] = np.asarray(box, float).reshape(6)
    parts = [head.tobytes(), np.array([size_one, nchunk], "<i4").tobytes()]
    for rows in np.array_split(data, nchunk):
        parts += [np.array([rows.size], "<i4").tobytes(), rows.astype("<f8").tobytes()]
    return b"".join(parts)
