"""The fits table: one row per fitted parameter, set beside the paper's value (``fits.csv``).

Columns: ``parameter, condition, value, std, n_points, paper_value, rel_deviation, status``,
then ``stderr_realizations, fit_stderr, n_realizations, band, verdict``.
``status`` is ``"ok"``, ``"failed: <message>"`` or, for a law the study's grid cannot feed,
``"not applicable to this grid: <why>"`` (:mod:`granflow.analysis.applicable`: not a
failure); a fit that did not converge leaves ``value``, ``std`` and
``rel_deviation`` empty (the paper value is never put in the value column). ``paper_value``
(from :mod:`granflow.core.paper_values`) is empty where the paper gives none, and
``rel_deviation = (value - paper_value) / paper_value``. Over realizations (seeds) ``value``
is the mean, ``stderr_realizations`` the standard error of that mean (std / sqrt(n), empty
with one realization), ``std`` = ``fit_stderr`` the fit's own one-sigma error (mean over
seeds), ``n_realizations`` the seeds whose fit converged. ``band`` is the registry's band
around the paper value (:class:`granflow.analysis.laws.Band`), ``verdict`` "in band",
"out of band", "failed: <why>", "not applicable" or "" (no paper value); ``law`` the
registry key of the fit (:data:`granflow.analysis.laws.LAWS`).
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path
from typing import Iterable, Sequence

from granflow.analysis import applicable, laws
from granflow.analysis.fitting import FitResult
from granflow.core.atomic import replacing
from granflow.core.paper_values import PAPER_VALUES, PaperValue, lookup

COLUMNS = ("parameter", "condition", "value", "std", "n_points", "paper_value",
           "rel_deviation", "status", "stderr_realizations", "fit_stderr", "n_realizations",
           "band", "verdict", "law")


def band_text(parameter: str, paper_value: float | None) -> str:
    """The registry's band of ``parameter`` as fits.csv quotes it ("" without a paper value)."""
    band = laws.band_of(parameter)
    if band is None or paper_value is None or not math.isfinite(paper_value):
        return ""
    return band.text(laws.parameter_units(parameter)[0])


def _num(x: float | None) -> float | str:
    """A finite float, or "" for missing / NaN / inf."""
    return float(x) if x is not None and math.isfinite(x) else ""


def fit_rows(fit: FitResult, condition: str,
             paper: tuple[PaperValue, ...] = PAPER_VALUES) -> list[dict[str, object]]:
    """Table rows (dicts keyed by :data:`COLUMNS`) for every parameter of one fit.

    Parameters
    ----------
    fit : FitResult
        A converged or failed fit.
    condition : str
        Run conditions, e.g. ``"gamma=0"`` or ``"theta=20, N=62500, gamma=2.13"``; used to
        find the paper value (:func:`granflow.core.paper_values.lookup`).
    paper : tuple of PaperValue
        The paper values to compare with.

    Returns
    -------
    list of dict
    """
    rows = []
    status = applicable.status(fit.converged, fit.message)
    for name, value in fit.params.items():
        pv = lookup(name, condition, paper)
        ref = pv.value if pv is not None else None
        val = _num(value) if fit.converged else ""
        std = _num(fit.stds.get(name)) if fit.converged else ""
        rel = (val - ref) / ref if (val != "" and ref not in (None, 0.0)) else ""
        rows.append({"parameter": name, "condition": condition, "value": val, "std": std,
                     "n_points": int(fit.n_points), "paper_value": _num(ref),
                     "rel_deviation": rel, "status": status, "stderr_realizations": "",
                     "fit_stderr": std, "n_realizations": int(fit.converged),
                     "band": band_text(name, ref),
                     "verdict": laws.verdict(name, val if val != "" else math.nan,
                                             ref if ref is not None else math.nan,
                                             fit.converged, fit.message),
                     "law": str(fit.extra.get("key", ""))})
    return rows


def table_rows(fits: Iterable[tuple[str, FitResult]],
               paper: tuple[PaperValue, ...] = PAPER_VALUES) -> list[dict[str, object]]:
    """Rows for many ``(condition, FitResult)`` pairs, in the given order."""
    return [row for condition, fit in fits for row in fit_rows(fit, condition, paper)]


def _cell(x: object) -> str:
    if isinstance(x, float):
        return repr(x)  # shortest string that round-trips
    return str(x)


def write_fits_csv(rows: Iterable[dict[str, object]], path: str | os.PathLike) -> Path:
    """:func:`write_rows_csv` with the fit table's :data:`COLUMNS`."""
    return write_rows_csv(rows, path, COLUMNS)


def write_rows_csv(rows: Iterable[dict[str, object]], path: str | os.PathLike,
                   columns: Sequence[str]) -> Path:
    """Write the rows to ``path`` atomically (:func:`granflow.core.atomic.replacing`), so a
    reader never sees a half-written table; ``columns`` in order.

    Returns
    -------
    pathlib.Path
        The written path.
    """
    path = Path(path)
    with replacing(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(columns), extrasaction="raise")
        writer.writeheader()
        for row in rows:
            unknown = set(row) - set(columns)
            if unknown:
                raise ValueError(f"row has unknown column(s) {sorted(unknown)}; "
                                 f"allowed: {', '.join(columns)}")
            writer.writerow({k: _cell(row.get(k, "")) for k in columns})
    return path


