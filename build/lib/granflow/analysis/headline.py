"""The README's headline table of the fitted laws, from ``fits.csv``.

One row per headline parameter of the registry (:attr:`granflow.analysis.laws.Law.headline`,
filtered by :attr:`~granflow.analysis.laws.Law.headline_condition`): the mean over
realizations ± its standard error (and the number of realizations), the fit's own error,
the paper's value, the registry's band around it and the verdict, worked out here from the
numbers and the band (never copied): *in band*, *out of band*, or *fit failed (why)*. A
failed fit shows neither a value nor the paper's value. Fits the preset's grid cannot make
(:data:`granflow.analysis.laws.GRID_LIMITED`) are said once, under the table.

A law whose fit failed takes one row, its parameters together, with the shortest reason
per realization (:func:`failure_text`): "3 finite h_stop for 3 parameters", not the fitter's
whole message once per parameter. No cell is longer than :data:`MAX_CELL` characters.

Given the fidelity ladder's rows (``ladder.csv``, :mod:`granflow.studies.ladder`), one more
column states the default rung's measured bias against a larger rung (:func:`bias_cell`):
quick's mean minus that rung's, ± the two standard errors combined. It is shown only where
that rung has at least :data:`MIN_BIAS_BEDS` realizations (beds); where none has, the column
is left out and the reason said once under the table.
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path
from typing import Iterable, Mapping, Sequence

from granflow.analysis import applicable, laws
from granflow.core import files
from granflow.core.paper_values import parse_condition

__all__ = ["HEADER", "FITS_COLUMNS", "LADDER_COLUMNS", "MAX_CELL", "MIN_BIAS_BEDS",
           "bias_cell", "bias_header", "failure_text", "headline_records", "is_grid_limited",
           "markdown", "markdown_of_csv", "read_table", "row_cells", "row_verdict",
           "short_reason"]

HEADER = ("law", "parameter", "condition", "granflow (mean ± s.e., n)", "fit's own ±",
          "paper", "band", "verdict")
#: the longest cell the table holds (characters)
MAX_CELL = 120
#: a bias against a larger rung is shown only from this many of its realizations
MIN_BIAS_BEDS = 2


def _num(text: object) -> float:
    try:
        return float(str(text))
    except ValueError:
        return math.nan


def _fmt(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}" if math.isfinite(x) else ""


def _shown(record: Mapping[str, str]) -> bool:
    """The record is one of the headline's (its law's headline parameter and condition)."""
    key = record.get("law", "")
    if key not in laws.LAWS:
        return False
    lw = laws.law(key)
    if record["parameter"] not in lw.headline:
        return False
    items = parse_condition(record["condition"])
    return all(items.get(k.lower()) == str(v).lower() for k, v in lw.headline_condition)


def headline_records(records: Iterable[Mapping[str, str]]) -> list[Mapping[str, str]]:
    """The fits.csv records the headline shows, in the file's order."""
    return [r for r in records if _shown(r)]


def _failed(record: Mapping[str, str]) -> bool:
    return str(record["status"]) != "ok"


def row_verdict(record: Mapping[str, str]) -> str:
    """"in band" / "out of band" / "fit failed (why)" / "no paper value", from the value,
    the paper's value and the registry's band."""
    status = str(record["status"])
    if _failed(record):
        return f"fit failed: {failure_text(status)}"
    v = laws.verdict(record["parameter"], _num(record["value"]), _num(record["paper_value"]))
    return v or "no paper value"


def short_reason(message: str) -> str:
    """The shortest reason of one fitter's failure ``message``: what is missing, without
    the advice ("3 finite h_stop for 3 parameters", "theta1_deg at its upper bound")."""
    text = " ".join(str(message).split())
    m = re.match(r"too few points: (\d+) finite point\(s\) with h_stop > 0 for (\d+) "
                 r"parameters", text)
    if m:
        return f"{m[1]} finite h_stop for {m[2]} parameters"
    m = re.match(r"(\w+) = \S+ at its (upper|lower) bound", text)
    if m:
        return f"{m[1]} at its {m[2]} bound"
    text = re.sub(r",? need(s)? at least.*$", "", text)
    text = re.sub(r" \([^()]*\)", "", text)
    text = re.split(r": the data |; ", text)[0].strip()
    return _clip(text, 60)


def _clip(text: str, width: int) -> str:
    """``text`` cut at a word to at most ``width`` characters (an ellipsis where cut)."""
    if len(text) <= width:
        return text
    return text[:width - 1].rsplit(" ", 1)[0].rstrip(",;:") + "…"


def failure_text(status: str) -> str:
    """A failed fit's ``status`` ("failed: ...", one message or "seed K: ..." per
    realization) as its shortest reasons, realizations with the same reason together:
    "seeds 1, 3: 3 finite h_stop for 3 parameters; seed 2: theta1_deg at its upper bound"."""
    text = str(status).removeprefix("failed: ")
    parts = re.split(r"(?:^|; )seed (\d+): ", text)
    if len(parts) < 3:  # one message for every realization
        return _clip(short_reason(text), MAX_CELL - len("fit failed: "))
    by_reason: dict[str, list[str]] = {}
    for seed, message in zip(parts[1::2], parts[2::2]):
        by_reason.setdefault(short_reason(message), []).append(seed)
    items = [f"seed{'s' if len(seeds) > 1 else ''} {', '.join(seeds)}: {reason}"
             for reason, seeds in by_reason.items()]
    return _clip("; ".join(items), MAX_CELL - len("fit failed: "))


def _band(record: Mapping[str, str]) -> str:
    band, ref = laws.band_of(record["parameter"]), _num(record["paper_value"])
    if band is None or not math.isfinite(ref):
        return ""
    lo, hi = band.limits(ref)
    return f"{_fmt(lo)} to {_fmt(hi)} ({band.text(laws.parameter_units(record['parameter'])[0])})"


def _granflow(record: Mapping[str, str]) -> str:
    v, se = _num(record["value"]), _num(record.get("stderr_realizations", ""))
    n = int(_num(record.get("n_realizations", "1")) if record.get("n_realizations") else 1)
    text = _fmt(v) + (f" ± {_fmt(se, 2)}" if math.isfinite(se) else "")
    return f"{text} (n = {n})"


def is_grid_limited(record: Mapping[str, str]) -> bool:
    """The fit is one the study's grid cannot make (said once, under the table)."""
    return applicable.is_not_applicable(record["status"])


def row_cells(record: Mapping[str, str], parameters: Sequence[str] = ()) -> list[str]:
    """The headline row of one fits.csv record, a cell per :data:`HEADER` column: a failed
    fit shows neither a value nor the paper's value, and names every parameter of
    ``parameters`` (its law's, failed together; default the record's own)."""
    lw = laws.law(record["law"])
    if _failed(record):
        names = ", ".join(parameters or [record["parameter"]])
        return [lw.equation, names, record["condition"], "", "", "", "", row_verdict(record)]
    return [lw.equation, record["parameter"], record["condition"], _granflow(record),
            _fmt(_num(record.get("fit_stderr", record["std"])), 2),
            _fmt(_num(record["paper_value"])), _band(record), row_verdict(record)]


def _rows(shown: Iterable[Mapping[str, str]]) -> list[tuple[Mapping[str, str], list[str]]]:
    """(record, parameters) per headline row, in the file's order: a converged parameter
    a row of its own, a failed law (law and condition) one row for all its parameters; the
    fits the grid cannot make left out (said under the table)."""
    rows: list[tuple[Mapping[str, str], list[str]]] = []
    failed: dict[tuple[str, str], list[str]] = {}
    for r in shown:
        if is_grid_limited(r):
            continue
        if not _failed(r):
            rows.append((r, [r["parameter"]]))
            continue
        key = (r["law"], r["condition"])
        if key not in failed:
            failed[key] = []
            rows.append((r, failed[key]))
        failed[key].append(r["parameter"])
    return rows


def _ladder_value(rows: Iterable[Mapping[str, str]], rung: str, parameter: str,
                  condition: str) -> tuple[float, float, int]:
    """(mean, its error, realizations) of one law at ``rung`` in ladder.csv rows: the
    standard error over realizations, else (one realization) the fit's own."""
    for r in rows:
        if (r["rung"], r["parameter"], r["condition"]) == (rung, parameter, condition):
            se = _num(r.get("stderr_realizations", ""))
            if not math.isfinite(se):
                se = _num(r.get("fit_stderr", ""))
            n = int(_num(r.get("n_realizations", "0")) or 0)
            return _num(r["value"]), se, n
    return math.nan, math.nan, 0


def bias_header(base: str, rung: str) -> str:
    return f"measured bias: {base} − {rung}"


def _bias(record: Mapping[str, str], ladder: Sequence[Mapping[str, str]], rung: str,
          base: str) -> tuple[str, int]:
    """(cell, realizations of ``rung``) of :func:`bias_cell` before the bed threshold."""
    if _failed(record):
        return "", 0
    q, qe, _ = _ladder_value(ladder, base, record["parameter"], record["condition"])
    v, ve, n = _ladder_value(ladder, rung, record["parameter"], record["condition"])
    if not (math.isfinite(q) and math.isfinite(v)):
        return "not measured", 0
    err = math.hypot(qe, ve) if math.isfinite(qe) and math.isfinite(ve) else math.nan
    text = f"{q - v:+.3g}" + (f" ± {err:.2g}" if math.isfinite(err) else "")
    return f"{text} (n = {n})", n


def bias_cell(record: Mapping[str, str], ladder: Iterable[Mapping[str, str]], rung: str,
              base: str = "quick") -> str:
    """The default rung's bias against ``rung`` for one headline record: ``base``'s mean
    minus ``rung``'s on the ladder, ± the two errors in quadrature, with ``rung``'s number
    of realizations; "not measured" where either rung has no value (a failed fit among
    them), nothing beside a failed fit, and nothing where ``rung`` has fewer than
    :data:`MIN_BIAS_BEDS` realizations (one bed is one draw, not a bias)."""
    cell, n = _bias(record, list(ladder), rung, base)
    return "" if 0 < n < MIN_BIAS_BEDS else cell


def markdown(records: Iterable[Mapping[str, str]],
             ladder: Iterable[Mapping[str, str]] | None = None,
             rung: str = "quick-base20x20") -> str:
    """The headline table (Markdown) of fits.csv ``records`` (dicts by column); with the
    ladder's rows, a column of quick's measured bias against ``rung`` (:func:`bias_cell`)
    where ``rung`` has at least :data:`MIN_BIAS_BEDS` realizations of some law, else the
    reason under the table."""
    shown = headline_records(records)
    rows = _rows(shown)
    ladder = list(ladder) if ladder is not None else None
    bias = [bias_cell(r, ladder, rung) for r, _ in rows] if ladder is not None else []
    with_bias = any(c and c != "not measured" for c in bias)
    header = list(HEADER) + ([bias_header("quick", rung)] if with_bias else [])
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for k, (r, parameters) in enumerate(rows):
        cells = row_cells(r, parameters) + ([bias[k]] if with_bias else [])
        lines.append("| " + " | ".join(_clip(c.replace("|", "/"), MAX_CELL)
                                       for c in cells) + " |")
    notes = [applicable.sentence(shown)]
    if ladder is not None:
        notes.append(f"The bias against {rung} is shown where {rung} has at least "
                     f"{MIN_BIAS_BEDS} beds" + ("." if with_bias else
                                                 f"; it has fewer for every law here, so "
                                                 f"the column is left out."))
    for note in notes:
        lines += ["", note] if note else []
    return "\n".join(lines) + "\n"


#: the fits.csv columns the headline reads (:data:`granflow.analysis.fit_table.COLUMNS` has
#: them all); the others it reads where present
FITS_COLUMNS = ("law", "parameter", "condition", "value", "std", "paper_value", "status")
#: the ladder.csv columns the bias reads (:func:`bias_cell`)
LADDER_COLUMNS = ("rung", "parameter", "condition", "value")


def read_table(path: str | Path, columns: Sequence[str], what: str = "") -> list[dict[str, str]]:
    """The rows of the CSV file ``path`` (dicts by column), once its header is checked.

    Raises
    ------
    ValueError
        Naming the file: no regular readable file (:func:`granflow.core.files.
        require_readable`), no header, a column named twice, or any of ``columns`` missing
        (named, with the columns the file has).
    """
    path = files.require_readable(path, what)
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        header = reader.fieldnames
        if not header:
            raise ValueError(f"{path}: empty, no header line; expected the columns "
                             f"{', '.join(columns)}")
        twice = sorted({c for c in header if header.count(c) > 1})
        if twice:
            raise ValueError(f"{path}: column(s) {', '.join(twice)} named twice in the header")
        missing = [c for c in columns if c not in header]
        if missing:
            raise ValueError(f"{path}: no column(s) {', '.join(missing)} (it has "
                             f"{', '.join(header)}); expected at least {', '.join(columns)}")
        return list(reader)


def markdown_of_csv(path: str | Path, ladder_csv: str | Path | None = None,
                    rung: str = "quick-base20x20") -> str:
    """:func:`markdown` of a fits.csv file (and of a ladder.csv, when given), their headers
    checked first (:func:`read_table`)."""
    ladder = None if ladder_csv is None else read_table(ladder_csv, LADDER_COLUMNS, "--ladder")
    return markdown(read_table(path, FITS_COLUMNS), ladder, rung)
