"""Damaged files of a study found before the workflow plans its jobs, and rebuilt by the same run.

A file a job reads is trusted only once it has been read whole: a netCDF dataset opened with
every variable's data read and the variables its readers need present, a JSON record parsed
with its keys, a table with its columns, a report page, a figure, and a finished scene run's
kept dumps (what :func:`granflow.run.reduction.check_kept_dumps` needs). :func:`heal` checks
every existing file of a study with the one verifier of its kind (:func:`kind_of`), names a
damaged one in one line and moves it aside into ``<logs>/heal/damaged/`` (the file a rule
writes: for a run whose kept dumps are damaged, its ``manifest.json``, so that the run is
redone; for an h_stop chain's step, the chain's summary with it, as no target names a step),
so that Snakemake, planning after it, finds the file missing and rebuilds it and what is
built from it in the same run. Each move is one line of ``<logs>/heal/heal.log``.

A file that passed is remembered by its size, modification time and inode (with its kind)
in ``<logs>/heal/verified.json``, so that a later run reads only what changed since.
"""

from __future__ import annotations

import csv
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Sequence

import netCDF4

from granflow.core.atomic import atomic_write_text
from granflow.run.reduction import check_kept_dumps

__all__ = ["Damaged", "Kind", "kind_of", "study_files", "Healed", "heal", "checks_files",
           "NETCDF_VARIABLES", "JSON_KEYS"]


class Damaged(Exception):
    """A file is not what its readers need; the message says why."""


#: the variables the readers of each dataset need (by file name)
NETCDF_VARIABLES: dict[str, tuple[str, ...]] = {
    "profiles.nc": ("z", "time", "phi", "density", "vx", "vy", "vz", "T", "sigma_xx",
                    "sigma_yy", "sigma_zz", "sigma_xz", "shear_rate", "free_surface"),
    "sweep.nc": ("scene", "scene_name", "theta", "gamma", "N", "seed", "steady", "z", "phi",
                 "vx", "T", "h_over_d", "v_s"),
    "hstop.nc": ("theta", "gamma", "lambda_over_d", "seed", "h_stop_over_d", "kind"),
    "fits.nc": ("law", "parameter", "value", "std", "status", "condition"),
    "phase.nc": ("theta", "h_over_d", "protocol", "seed", "gamma_a", "gamma_lo", "gamma_hi"),
}
#: the keys the readers of each JSON record need (by file name; ``step~K.json`` as ``step``)
JSON_KEYS: dict[str, tuple[str, ...]] = {
    "manifest.json": ("scene", "segments", "reduced_segments", "n_bed", "steady"),
    "hstop.json": ("status", "kind", "theta", "gamma", "seed", "h_stop_over_d", "probes"),
    "step": ("status", "probes", "settings"),
    "phase.json": ("status", "kind", "theta", "h_over_d", "protocol", "seed", "gamma_a",
                   "probes"),
}
#: the columns the report reads of the fit table
CSV_COLUMNS: dict[str, tuple[str, ...]] = {
    "fits.csv": ("parameter", "condition", "value", "std", "paper_value", "status"),
}


@dataclass(frozen=True)
class Kind:
    """How one kind of file is verified: ``check(path)`` raises :class:`Damaged`; ``reads``
    lists the files the check reads (the file itself, or a run's manifest and kept dumps)."""

    name: str
    check: Callable[[Path], None]
    reads: Callable[[Path], list[Path]] = lambda path: [path]
    #: files built from this one that no target would rebuild (moved aside with it)
    feeds: Callable[[Path], list[Path]] = lambda path: []


def _netcdf(variables: Sequence[str]) -> Callable[[Path], None]:
    def check(path: Path) -> None:
        try:
            with netCDF4.Dataset(path) as ds:
                ds.set_auto_maskandscale(False)
                for var in ds.variables.values():
                    var[...]  # every value read: a cut or corrupt chunk fails here
                missing = [v for v in variables if v not in ds.variables]
        except Exception as err:  # noqa: BLE001 - any failure to read it is damage
            raise Damaged(f"not a readable netCDF file ({_short(err)})") from None
        if missing:
            raise Damaged(f"a netCDF file without its variable(s) {missing}")
    return check


def _json(keys: Sequence[str]) -> Callable[[Path], None]:
    def check(path: Path) -> None:
        try:
            data = json.loads(path.read_bytes())
        except (OSError, UnicodeDecodeError, ValueError) as err:
            raise Damaged(f"not a JSON record ({_short(err)})") from None
        if not isinstance(data, dict):
            raise Damaged("a JSON value that is not a record")
        missing = [k for k in keys if k not in data]
        if missing:
            raise Damaged(f"a JSON record without its key(s) {missing}")
    return check


def _csv(columns: Sequence[str]) -> Callable[[Path], None]:
    def check(path: Path) -> None:
        try:
            text = path.read_text()
            rows = list(csv.reader(text.splitlines()))
        except (OSError, UnicodeDecodeError, csv.Error) as err:
            raise Damaged(f"not a CSV table ({_short(err)})") from None
        if not text.endswith("\n") or not rows:
            raise Damaged("a CSV table cut short")
        missing = [c for c in columns if c not in rows[0]]
        if missing:
            raise Damaged(f"a CSV table without its column(s) {missing}")
        if any(len(r) != len(rows[0]) for r in rows[1:]):
            raise Damaged("a CSV table with a row of the wrong length (cut short?)")
    return check


def _html(path: Path) -> None:
    data = path.read_bytes()
    if not data.lstrip().lower().startswith(b"<!doctype html") or \
            not data.rstrip().endswith(b"</html>"):
        raise Damaged("not a whole HTML page (no doctype or no closing </html>)")


def _png(path: Path) -> None:
    data = path.read_bytes()
    if not data.startswith(b"\x89PNG\r\n\x1a\n") or not data.endswith(b"IEND\xaeB`\x82"):
        raise Damaged("not a whole PNG image (no signature or no IEND chunk at its end)")


def _pdf(path: Path) -> None:
    data = path.read_bytes()
    if not data.startswith(b"%PDF-") or b"%%EOF" not in data[-1024:]:
        raise Damaged("not a whole PDF document (no header or no %%EOF at its end)")


def _run(manifest: Path) -> None:
    _json(JSON_KEYS["manifest.json"])(manifest)
    try:
        check_kept_dumps(manifest)
    except (OSError, ValueError, KeyError, TypeError, RuntimeError) as err:
        raise Damaged(f"a kept dump of this finished run is damaged ({_short(err, 300)}); "
                      "the run is redone") from None


def _run_reads(manifest: Path) -> list[Path]:
    try:
        m = json.loads(manifest.read_bytes())
        return [manifest] + [manifest.parent / s[key] for s in m["segments"]
                             if s["index"] in m["reduced_segments"]
                             for key in ("atom_dump", "contact_dump")]
    except (OSError, ValueError, KeyError, TypeError):
        return [manifest]


def _short(err: BaseException, n: int = 200) -> str:
    return " ".join(str(err).split())[:n] or type(err).__name__


def kind_of(path: str | os.PathLike) -> Kind | None:
    """The verifier of a study's file, told by its name; None for a file not checked.

    A ``manifest.json`` stands for its finished run: the record and its kept dumps.
    """
    name = Path(path).name
    if name in NETCDF_VARIABLES:
        return Kind(f"netCDF {name}", _netcdf(NETCDF_VARIABLES[name]))
    if name == "manifest.json":
        return Kind("finished run", _run, _run_reads)
    if name.startswith("step~") and name.endswith(".json"):
        # a chain's steps are unrolled as the chain runs, so no target names them: its
        # summary goes too, and rebuilding that redoes the step
        return Kind("chain step", _json(JSON_KEYS["step"]),
                    feeds=lambda path: [path.parent / "hstop.json"])
    if name in JSON_KEYS:
        return Kind(f"JSON {name}", _json(JSON_KEYS[name]))
    if name in CSV_COLUMNS:
        return Kind(f"CSV {name}", _csv(CSV_COLUMNS[name]))
    suffix = Path(name).suffix
    return {".html": Kind("HTML page", _html), ".png": Kind("PNG figure", _png),
            ".pdf": Kind("PDF figure", _pdf)}.get(suffix)


def study_files(results: str | os.PathLike, scenes: Iterable[str], chains: Iterable[str],
                phase_chains: Iterable[str]) -> list[Path]:
    """The existing files of a study that jobs read or that the workflow makes, in the order
    they are built: every scene run (its ``run/manifest.json``) and its ``profiles.nc``, the
    sweep, every h_stop chain's steps and summary, ``hstop.nc``, every phase chain's summary,
    ``phase.nc``, the fits, the figures and the report's pages."""
    results = Path(results)
    out: list[Path] = []
    for name in scenes:
        out += [results / "scenes" / name / "run" / "manifest.json",
                results / "scenes" / name / "profiles.nc"]
    out.append(results / "sweep" / "sweep.nc")
    for name in chains:
        chain = results / "hstop" / name
        steps = chain.glob("step~*.json") if chain.is_dir() else []
        out += sorted(steps, key=lambda p: int(p.stem.split("~")[1]) if
                      p.stem.split("~")[1].isdigit() else -1)
        out.append(chain / "hstop.json")
    out.append(results / "hstop" / "hstop.nc")
    out += [results / "phase" / name / "phase.json" for name in phase_chains]
    out += [results / "phase" / "phase.nc", results / "fits" / "fits.nc",
            results / "tables" / "fits.csv"]
    for folder, pattern in (("figures", "fig*.png"), ("figures", "fig*.pdf"),
                            ("report", "*.html")):
        if (results / folder).is_dir():
            out += sorted((results / folder).glob(pattern))
    return [p for p in out if p.is_file()]


#: Snakemake flags of a run that executes no job: it moves nothing and checks nothing
#: (``--touch`` marks the outputs as they are up to date, whatever they hold)
NO_CHECK_FLAGS = frozenset({"--touch", "-t", "--lint", "--summary", "-S", "--detailed-summary",
                            "-D", "--list-rules", "--list", "-l", "--list-target-rules", "--lt",
                            "--unlock", "--dag", "--rulegraph", "--filegraph", "--d3dag",
                            "--cleanup-metadata", "--cm", "--delete-all-output",
                            "--delete-temp-output"})


def checks_files(argv: Sequence[str]) -> bool:
    """Whether a Snakemake invoked with ``argv`` checks the study's files (see
    :data:`NO_CHECK_FLAGS`)."""
    return not NO_CHECK_FLAGS & set(argv)


@dataclass(frozen=True)
class Healed:
    """A damaged file: what was wrong, the file moved aside (``removed``) and where to."""

    path: str
    why: str
    removed: str
    aside: str
    moved: bool = True  # False: named only (a dry run)

    @property
    def rebuilt(self) -> bool:
        """Moved aside, and the workflow has written the file again."""
        return self.moved and Path(self.removed).is_file()


def _stamp(paths: Sequence[Path], kind: Kind) -> list:
    out: list = [kind.name]
    for p in paths:
        try:
            st = p.stat()
        except OSError:
            return []  # a file it reads is missing: never taken as verified
        out.append([str(p), st.st_size, st.st_mtime_ns, st.st_ino])
    return out


def _load_verified(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def heal(files: Iterable[str | os.PathLike], store: str | os.PathLike, *, move: bool = True,
         say: Callable[[str], None] = print) -> list[Healed]:
    """Verify ``files`` (each by :func:`kind_of`); move each damaged one aside; return them.

    Parameters
    ----------
    files
        The files to check (those missing are skipped); relative to the working directory,
        as the workflow names them.
    store
        The directory of the verification record, the moved files and the log
        (``<logs>/heal``).
    move
        False: only name the damaged files (a dry run moves nothing; it records what
        passed).
    say
        Where the one line per damaged file goes.
    """
    store = Path(store)
    record = store / "verified.json"
    verified = _load_verified(record)
    seen: dict[str, list] = {}
    healed: list[Healed] = []
    for path in map(Path, files):
        kind = kind_of(path)
        if kind is None or not path.is_file():
            continue
        key = str(path)
        stamp = _stamp(kind.reads(path), kind)
        if stamp and verified.get(key) == stamp:
            seen[key] = stamp
            continue
        try:
            kind.check(path)
        except (Damaged, OSError) as err:
            why = str(err) if isinstance(err, Damaged) else f"unreadable ({_short(err)})"
            aside = store / "damaged" / (path.relative_to(path.anchor) if path.is_absolute()
                                         else path)
            if not move:
                healed.append(Healed(key, why, key, str(aside), moved=False))
                say(f"granflow heal: {key}: {why}; a run without -n moves it aside and "
                    "rebuilds it")
                continue
            try:
                aside.parent.mkdir(parents=True, exist_ok=True)
                os.replace(path, aside)
                fed = [p for p in kind.feeds(path) if p.is_file()]
                for p in fed:
                    os.replace(p, aside.with_name(p.name))
            except OSError as move_err:
                healed.append(Healed(key, why, key, str(aside), moved=False))
                say(f"granflow heal: {key}: {why}; it cannot be moved aside "
                    f"({_short(move_err)}): remove it, then run again")
                continue
            healed.append(Healed(key, why, key, str(aside)))
            with_fed = "".join(f" (and {p}, built from it)" for p in fed)
            say(f"granflow heal: {key}: {why}; moved to {aside}{with_fed}, to be rebuilt")
            with open(store / "heal.log", "a") as log:
                log.write(f"{time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}\t{key}\t"
                          f"{why}\t{aside}\n")
            continue
        stamp = _stamp(kind.reads(path), kind)
        if stamp:
            seen[key] = stamp
    if seen != verified or (move and healed):
        store.mkdir(parents=True, exist_ok=True)
        atomic_write_text(record, json.dumps(seen, indent=0, sort_keys=True))
    return healed
