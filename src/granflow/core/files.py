"""The files a command reads and writes, checked before it opens any.

An input must be a regular file this process may read: a named pipe would block the reader
until something writes to it, a device would be read without end, a directory fails deep in
a parser. An output must be writable: an existing regular file with write permission, or a
new name whose directory (or its nearest existing ancestor, when the writer makes the rest)
is a writable directory. Both are judged from ``os.stat`` and ``os.access`` alone, never by
opening the file, so a named pipe is refused at once.

A file whose mode has no write bit (``chmod a-w``) counts as read-only even for root, who
may write it regardless: a command never replaces a file its owner marked read-only.
"""

from __future__ import annotations

import os
import shutil
import stat
from pathlib import Path
from typing import Iterable

__all__ = ["file_kind", "require_readable", "require_writable", "require_all_writable"]


def file_kind(path: str | os.PathLike) -> str:
    """What stands at ``path``, in words: ``"a regular file"``, ``"a directory"``, ``"a named
    pipe"``, ``"a character device"``, ``"a block device"``, ``"a socket"`` or ``"missing"``
    (a dangling symbolic link too)."""
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return "missing"
    for test, kind in ((stat.S_ISREG, "a regular file"), (stat.S_ISDIR, "a directory"),
                       (stat.S_ISFIFO, "a named pipe"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "not a regular file"


def _read_only(path: Path) -> bool:
    """No write permission for this process, or no write bit in the mode at all."""
    return not os.access(path, os.W_OK) or not os.stat(path).st_mode & 0o222


def require_readable(path: str | os.PathLike, what: str = "",
                     error: type[Exception] = ValueError) -> Path:
    """Return ``path`` if it names a regular file this process may read; raise otherwise.

    Parameters
    ----------
    path
        The input file.
    what
        How the command names the input in the message (e.g. ``"--ladder"``); the message
        starts with it, then the path.
    error
        The exception raised (a ``ValueError`` by default; the config reader raises its
        :class:`~granflow.core.errors.ConfigError`).

    Returns
    -------
    pathlib.Path
        ``path``, as a path.

    Raises
    ------
    ValueError
        (or ``error``) naming the path and what stands there: missing, a directory, a named
        pipe, a device, a socket, or a file this process may not read.
    """
    path = Path(path)
    name = f"{what} {path}" if what else str(path)
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        raise error(f"{name}: no such file") from None
    except OSError as err:
        raise error(f"{name}: cannot read it ({err.strerror or err})") from None
    if not stat.S_ISREG(mode):
        raise error(f"{name} is not a regular file ({file_kind(path)}): give a file to read")
    if not os.access(path, os.R_OK):
        raise error(f"{name}: no permission to read it")
    return path


def require_writable(path: str | os.PathLike, what: str = "", *, directory: bool = False,
                     make_parents: bool = True, error: type[Exception] = ValueError) -> Path:
    """Return ``path`` if the command may write it; raise otherwise, writing nothing.

    Parameters
    ----------
    path
        The output: a file to (re)write, or with ``directory`` a directory to write into.
    what
        How the command names the output in the message (e.g. ``"-o"``).
    directory
        ``path`` is a directory the command writes files into (made if missing).
    make_parents
        The writer makes missing parent directories (:func:`granflow.core.atomic.replacing`
        does): the nearest existing ancestor must be a writable directory. Without it the
        parent itself must exist.
    error
        The exception raised (a ``ValueError`` by default).

    Returns
    -------
    pathlib.Path
        ``path``, as a path.

    Raises
    ------
    ValueError
        (or ``error``) naming the path and why: a directory where a file goes (or the
        reverse), a named pipe or a device, a read-only file or directory, or no directory
        to write it in.
    """
    path = Path(path)
    name = f"{what} {path}" if what else str(path)
    kind = file_kind(path)
    if kind != "missing":
        if directory and kind != "a directory":
            raise error(f"{name} is {kind}, not a directory: give the directory to write into")
        if not directory and kind == "a directory":
            raise error(f"{name} is a directory: give the file to write")
        if not directory and kind != "a regular file":
            raise error(f"{name} is not a regular file ({kind}): give the file to write")
        if _read_only(path):
            raise error(f"{name} is read-only: make it writable or write elsewhere")
        return path
    parent = path.absolute().parent
    if not make_parents and file_kind(parent) != "a directory":
        raise error(f"{name}: no directory {parent}")
    parent = nearest_existing(parent)
    if file_kind(parent) != "a directory":
        raise error(f"{name}: {parent} is {file_kind(parent)}, not a directory")
    if _read_only(parent):
        raise error(f"{name}: the directory {parent} is read-only")
    return path


def nearest_existing(path: str | os.PathLike) -> Path:
    """``path`` if it exists, else its nearest existing ancestor (the root at the last)."""
    path = Path(path).absolute()
    while file_kind(path) == "missing" and path != path.parent:
        path = path.parent
    return path


def require_all_writable(paths: Iterable[str | os.PathLike], what: str = "") -> None:
    """:func:`require_writable` for every file of ``paths``: a command calls it with all its
    outputs before it writes the first."""
    for path in paths:
        require_writable(path, what)


#: a disk with less free space than this (or than a run's outputs need) counts as full
MIN_FREE_BYTES = 1 << 20


def size_words(n: float) -> str:
    """``n`` bytes in words: 812 bytes, 24.6 kB, 3.1 MB, ..."""
    units = ("bytes", "kB", "MB", "GB", "TB")
    i = 0
    while n >= 1000 and i < len(units) - 1:
        n, i = n / 1000, i + 1
    return f"{n:.0f} bytes" if i == 0 else f"{n:.1f} {units[i]}"


def full_disk(path: str | Path, need: int = MIN_FREE_BYTES, *,
              known: bool = False) -> str | None:
    """The words for a full disk, naming it and its free space, when the file system
    holding ``path`` has less than ``need`` bytes (at least :data:`MIN_FREE_BYTES`) free for
    this process, or whatever it has when ``known`` (a write failed with ENOSPC); else None
    (and None when the free space cannot be read)."""
    try:
        usage = shutil.disk_usage(path)
    except OSError:
        return None
    if not known and usage.free >= max(need, MIN_FREE_BYTES):
        return None
    return (f"the disk holding {path} is full ({size_words(usage.free)} free of "
            f"{size_words(usage.total)}): free space there and run again")
