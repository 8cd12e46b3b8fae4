"""How a fit of the sweep and h_stop datasets is labelled: the law's key and extras every
:class:`~granflow.analysis.fitting.FitResult` of the analysis carries, a fit that was not made
(a failure, or a law the grid cannot feed: :mod:`granflow.analysis.applicable`), and the
unsteady scenes a fit left out."""

from __future__ import annotations

import dataclasses
from typing import Any

from granflow.analysis import applicable, laws
from granflow.analysis.applicable import PREFIX as NA
from granflow.analysis.fit_store import Pair
from granflow.analysis.fitting import FitResult, failed
from granflow.core.paper_values import Condition


def tag_fit(fit: FitResult, key: str, **extra: Any) -> FitResult:
    """Copy of ``fit`` with ``extra["key"]`` and more extras set."""
    return dataclasses.replace(fit, extra={**fit.extra, "key": key, **extra})


def not_made(key: str, message: str, n_points: int = 0, **extra: Any) -> FitResult:
    """A fit of law ``key`` that was not made: a failure, or, when ``message`` starts with
    :data:`granflow.analysis.applicable.PREFIX`, a law the grid cannot feed."""
    lw = laws.law(key)
    return failed(lw.name, lw.params, message, n_points, key=key, **extra)


def grid_too_small(key: str, have: int, what: str) -> str:
    """The not-applicable message of law ``key`` when the grid has fewer ``what`` (``have``)
    than it needs (:func:`granflow.analysis.applicable.need`), else ""."""
    n = applicable.need(key)
    if have >= n:
        return ""
    return f"{NA}{have} {what} in the grid; {laws.law(key).equation} needs at least {n}"


def renamed(fit: FitResult, key: str) -> FitResult:
    """``fit`` under the name of the registered law ``key`` (a fit function shared by laws)."""
    return dataclasses.replace(fit, name=laws.law(key).name)


def with_exclusions(fit: FitResult, key: str, info: dict[str, Any], **extra: Any) -> FitResult:
    """Tag a multi-scene fit; a failure also says how many unsteady scenes were left out."""
    fit = tag_fit(fit, key, **info, **extra)
    n = info.get("n_excluded_unsteady", 0)
    if not fit.converged and n:
        fit = dataclasses.replace(fit, message=f"{fit.message} ({n} unsteady scene(s) "
                                  "excluded)")
    return fit


def excluded_scene(key: str, cond: Condition, m: dict[str, Any], **extra: Any) -> Pair:
    """A per-scene fit of an unsteady scene, reported as left out."""
    return cond, not_made(key, f"excluded: scene not steady ({m['steady_reason']})",
                          scene=m["scene"], **extra)
