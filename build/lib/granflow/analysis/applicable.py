"""Which laws a study's grid can feed: "not applicable to this grid" is not a failure.

A law whose inputs the grid cannot make (no h_stop chain, no vibrated scene at an angle, fewer
tested points than the law has parameters + 1, ...) is reported with a message that starts
with :data:`PREFIX`. Such a fit is neither converged nor failed: ``fits.csv`` and ``fits.nc``
give it the status ``"not applicable to this grid: <why>"`` (:func:`status`), the end-of-run
summary, the report and the README's headline say it once (:func:`sentence`), and a failure
is what the grid should have made and did not.

The decisions here read the grid alone (the coordinates of the sweep's scenes and of the
h_stop cases), never the data, so the planned grid decides them as well as the finished one.
"""

from __future__ import annotations

from typing import Iterable, Mapping

import numpy as np
import xarray as xr

from granflow.analysis import laws

__all__ = ["NOT_APPLICABLE", "PREFIX", "is_not_applicable", "status", "why", "need",
           "flow_rule_groups", "largest_gamma_set", "sentence"]

#: the start of the message (and of the status) of such a fit
PREFIX = laws.GRID_LIMITED
#: what a fits.csv status says of a law the grid cannot feed
NOT_APPLICABLE = PREFIX.removesuffix(": ")


def is_not_applicable(text: str) -> bool:
    """A fit's message or status says the grid cannot feed the law."""
    return str(text).startswith(PREFIX)


def status(converged: bool, message: str) -> str:
    """``"ok"``, ``"not applicable to this grid: <why>"`` or ``"failed: <why>"``."""
    if converged:
        return "ok"
    if is_not_applicable(message):
        return str(message)
    return f"failed: {message or 'no reason given'}"


def why(message: str) -> str:
    """The reason of a not-applicable message, without :data:`PREFIX`."""
    return str(message).removeprefix(PREFIX)


def need(key: str) -> int:
    """Grid points a law fitted across grid points needs: its parameters + 1."""
    return len(laws.law(key).params) + 1


def flow_rule_groups(hstop: xr.Dataset | None) -> dict[tuple[float, float], int]:
    """{(Γ, λ/d): number of angles tested} of the h_stop cases (empty without any)."""
    if hstop is None or "case" not in hstop.dims or hstop.sizes["case"] == 0:
        return {}
    th = hstop["theta"].values.astype(float)
    g = hstop["gamma"].values.astype(float)
    lam = hstop["lambda_over_d"].values.astype(float)
    out: dict[tuple[float, float], set[float]] = {}
    for t, gg, ll in zip(th, g, lam):
        out.setdefault((round(float(gg), 9), round(float(ll), 9)), set()).add(round(float(t), 9))
    return {k: len(v) for k, v in out.items()}


def largest_gamma_set(hstop: xr.Dataset | None, lambda_over_d: float) -> tuple[int, int]:
    """(distinct Γ, cases) at the angle of the h_stop grid at ``lambda_over_d`` with the most
    distinct Γ: what Fig. 6's Γc can be fitted on at best ((0, 0) without a case)."""
    if hstop is None or "case" not in hstop.dims or hstop.sizes["case"] == 0:
        return 0, 0
    th = hstop["theta"].values.astype(float)
    g = hstop["gamma"].values.astype(float)
    at = np.isclose(hstop["lambda_over_d"].values.astype(float), lambda_over_d)
    best = (0, 0)
    for t in np.unique(th[at]):
        sel = at & np.isclose(th, t)
        best = max(best, (len({round(float(x), 9) for x in g[sel]}), int(sel.sum())))
    return best


def sentence(records: Iterable[Mapping[str, str]]) -> str:
    """One sentence for the fits.csv records whose law the grid cannot feed: each law
    once, with its conditions and the reason ("" when there is none)."""
    seen: dict[str, dict[str, list[str]]] = {}
    for r in records:
        if not is_not_applicable(r.get("status", "")):
            continue
        key = r.get("law", "")
        eq = laws.law(key).equation if key in laws.LAWS else (key or r["parameter"])
        name = f"{eq} ({key})" if key else eq
        reasons = seen.setdefault(name, {})
        conds = reasons.setdefault(why(r["status"]), [])
        if r["condition"] not in conds:
            conds.append(r["condition"])
    if not seen:
        return ""
    parts = []
    for name, reasons in seen.items():
        parts.append(name + ": " + "; ".join(
            f"{reason} [{' | '.join(conds)}]" for reason, conds in reasons.items()))
    n = len(seen)
    return (f"{n} law{'s' if n != 1 else ''} {NOT_APPLICABLE} (its inputs are not in the "
            "study's grid, not a failure): " + "; ".join(parts) + ".")
