"""The one atomic writer: a file is written under a temporary name, then renamed into place.

A reader (or a rerun after a kill) never sees a half-written file: either the old file or
the whole new one. Every file granflow writes whole (datasets, tables, JSON records, figures,
binary dumps rewritten in place) goes through :func:`replacing`.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

__all__ = ["replacing", "atomic_write_text"]


def _part_name(path: str | os.PathLike) -> Path:
    """The temporary name ``path`` is written under: ``<name>.part`` beside it."""
    path = Path(path)
    return path.with_name(path.name + ".part")


@contextmanager
def replacing(path: str | os.PathLike, tmp: str | os.PathLike | None = None) -> Iterator[Path]:
    """Yield the temporary path to write; on success rename it to ``path`` atomically.

    Parameters
    ----------
    path
        The file to (re)place. Its directory is created if missing; a directory at
        ``path`` is refused.
    tmp
        The temporary name (default ``<name>.part``); it must lie in the same directory
        (a rename across file systems is not atomic).

    On an exception the temporary file is deleted and the exception propagates: no
    half-written file is left behind and ``path`` keeps its old content.
    """
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"cannot write {path}: it is a directory")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tmp) if tmp is not None else _part_name(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`replacing`)."""
    with replacing(path) as tmp:
        tmp.write_text(text)
