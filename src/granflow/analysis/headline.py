"""The README's headline table of the fitted laws, from ``fits.csv``.

One row per headline parameter of the registry (:attr:`granflow.analysis.laws.Law.headline`,
filtered by :attr:`~granflow.analysis.laws.Law.headline_condition`): the mean over
realizations ± its standard error (and the number of realizations), the fit's own error,
the paper's value, the registry's band around it and the verdict, worked out here from the
numbers and the band (never copied): *in band*, *out of band*, or *fit failed (why)*. A
failed fit shows neither a value nor the paper's value. Fits the preset's grid cannot make
(:data:`granflow.analysis.laws.GRID_LIMITED`) are said once, under the table.

Given the fidelity ladder's rows (``ladder.csv``, :mod:`granflow.studies.ladder`), one more
column states the default rung's measured bias against a larger rung (:func:`bias_cell`):
quick's mean minus that rung's, ± the two standard errors combined.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Iterable, Mapping, Sequence

from granflow.analysis import applicable, laws
from granflow.core import files
from granflow.core.paper_values import parse_condition

__all__ = ["HEADER", "FITS_COLUMNS", "LADDER_COLUMNS", "bias_cell", "bias_header",
           "headline_records", "is_grid_limited", "markdown", "markdown_of_csv", "read_table",
           "row_cells", "row_verdict"]

HEADER = ("law", "parameter", "condition", "granflow (mean ± s.e., n)", "fit's own ±",
          "paper", "band", "verdict")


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
        return f"fit failed ({status.removeprefix('failed: ')})"
    v = laws.verdict(record["parameter"], _num(record["value"]), _num(record["paper_value"]))
    return v or "no paper value"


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


def _grid_limited(records: Iterable[Mapping[str, str]]) -> str:
    """One sentence for the fits the study's grid cannot make (each law once)."""
    return applicable.sentence(records)


def is_grid_limited(record: Mapping[str, str]) -> bool:
    """The fit is one the study's grid cannot make (said once, under the table)."""
    return applicable.is_not_applicable(record["status"])


def row_cells(record: Mapping[str, str]) -> list[str]:
    """The headline row of one fits.csv record, a cell per :data:`HEADER` column: a failed
    fit shows neither a value nor the paper's value."""
    lw = laws.law(record["law"])
    if _failed(record):
        return [lw.equation, record["parameter"], record["condition"], "", "", "", "",
                row_verdict(record)]
    return [lw.equation, record["parameter"], record["condition"], _granflow(record),
            _fmt(_num(record.get("fit_stderr", record["std"])), 2),
            _fmt(_num(record["paper_value"])), _band(record), row_verdict(record)]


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


def bias_cell(record: Mapping[str, str], ladder: Iterable[Mapping[str, str]], rung: str,
              base: str = "quick") -> str:
    """The default rung's bias against ``rung`` for one headline record: ``base``'s mean
    minus ``rung``'s on the ladder, ± the two errors in quadrature, with ``rung``'s number
    of realizations; "not measured" where either rung has no value (a failed fit among
    them), nothing beside a failed fit."""
    if _failed(record):
        return ""
    ladder = list(ladder)
    q, qe, _ = _ladder_value(ladder, base, record["parameter"], record["condition"])
    v, ve, n = _ladder_value(ladder, rung, record["parameter"], record["condition"])
    if not (math.isfinite(q) and math.isfinite(v)):
        return "not measured"
    err = math.hypot(qe, ve) if math.isfinite(qe) and math.isfinite(ve) else math.nan
    text = f"{q - v:+.3g}" + (f" ± {err:.2g}" if math.isfinite(err) else "")
    return f"{text} (n = {n})"


def markdown(records: Iterable[Mapping[str, str]],
             ladder: Iterable[Mapping[str, str]] | None = None,
             rung: str = "quick-base20x20") -> str:
    """The headline table (Markdown) of fits.csv ``records`` (dicts by column); with the
    ladder's rows, a column of quick's measured bias against ``rung`` (:func:`bias_cell`)."""
    records = list(records)
    ladder = list(ladder) if ladder is not None else None
    shown = headline_records(records)
    limited = _grid_limited(shown)
    header = list(HEADER) + ([bias_header("quick", rung)] if ladder is not None else [])
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in shown:
        if is_grid_limited(r):
            continue
        cells = row_cells(r) + ([bias_cell(r, ladder, rung)] if ladder is not None else [])
        lines.append("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")
    if limited:
        lines += ["", limited]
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
