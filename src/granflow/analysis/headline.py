"""The README's headline table of the fitted laws, from ``fits.csv``.

One row per headline parameter of the registry (:attr:`granflow.analysis.laws.Law.headline`,
filtered by :attr:`~granflow.analysis.laws.Law.headline_condition`): the mean over
realizations ± its standard error (and the number of realizations), the fit's own error,
the paper's value, the registry's band around it and the verdict, worked out here from the
numbers and the band (never copied): *in band*, *out of band*, or *fit failed (why)*. A
failed fit shows neither a value nor the paper's value. Fits the preset's grid cannot make
(:data:`granflow.analysis.laws.GRID_LIMITED`) are said once, under the table.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Iterable, Mapping

from granflow.analysis import laws
from granflow.core.paper_values import parse_condition

__all__ = ["HEADER", "headline_records", "is_grid_limited", "markdown", "markdown_of_csv",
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
    """One sentence for the fits the preset's grid cannot make (each fit once)."""
    seen: dict[str, list[str]] = {}
    for r in records:
        if is_grid_limited(r):
            lw = laws.law(r["law"]).equation if r.get("law") in laws.LAWS else r["law"]
            conds = seen.setdefault(lw, [])
            if r["condition"] not in conds:
                conds.append(r["condition"])
    if not seen:
        return ""
    parts = [f"{eq} at {'; '.join(conds)}" for eq, conds in seen.items()]
    return ("Not made by this preset's grid (it tests fewer angles than the law has "
            "parameters + 1, whatever the data): " + "; ".join(parts) + ".")


def is_grid_limited(record: Mapping[str, str]) -> bool:
    """The fit is one the preset's grid cannot make (said once, under the table)."""
    return str(record["status"]).startswith("failed: " + laws.GRID_LIMITED)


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


def markdown(records: Iterable[Mapping[str, str]]) -> str:
    """The headline table (Markdown) of fits.csv ``records`` (dicts by column)."""
    records = list(records)
    shown = headline_records(records)
    limited = _grid_limited(shown)
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    for r in shown:
        if is_grid_limited(r):
            continue
        lines.append("| " + " | ".join(c.replace("|", "/") for c in row_cells(r)) + " |")
    if limited:
        lines += ["", limited]
    return "\n".join(lines) + "\n"


def markdown_of_csv(path: str | Path) -> str:
    """:func:`markdown` of a fits.csv file."""
    with open(path, newline="", encoding="utf-8") as fh:
        return markdown(csv.DictReader(fh))
