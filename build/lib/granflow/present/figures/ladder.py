"""The fidelity ladder's figure: each law against the rung's measured cost.

One panel per law that has a paper value and a value at one rung at least
(:func:`granflow.studies.ladder.ladder_dataset`): x the rung's measured core-hours of one
realization (log axis; :func:`cost_axis`),
y the mean over realizations with the standard error as error bar (the fit's own standard
error where a rung has one realization), each realization a small grey point, the paper's
value a line and its band (where the law registry gives one) a shaded range. Rungs are
labelled by name beside their points. The y axis names the parameter by its symbol and
units (:func:`granflow.analysis.laws.axis_label`); the log x axis has labelled ticks at 1,
2 and 5 per decade.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter  # noqa: E402

from granflow.analysis import laws as law_registry  # noqa: E402
from granflow.present.figures import style  # noqa: E402
from granflow.present.figures.style import LADDER_RC  # noqa: E402


def cost_axis(ds: xr.Dataset) -> tuple[np.ndarray, str]:
    """Each rung's measured cost of one realization (the mean over its seeds) and the axis
    label: the core-hours its LIGGGHTS runs held (ranks x wall, from the run manifests)
    where every measured rung has them, else the CPU time Snakemake's benchmark files
    sampled (which misses the tail of short processes)."""
    def per_seed(var: str) -> np.ndarray:
        if var not in ds:
            return np.full(ds.sizes["rung"], np.nan)
        v = ds[var].values
        n = np.isfinite(v).sum(axis=1)
        return np.where(n > 0, np.nansum(v, axis=1) / np.maximum(n, 1), np.nan)

    cpu, held = per_seed("core_hours_per_seed"), per_seed("run_core_hours_per_seed")
    if np.isfinite(held).any() and all(math.isfinite(h) for h, c in zip(held, cpu)
                                       if math.isfinite(c)):
        return held, "core-hours per realization (held by the runs)"
    return cpu, "core-hours per realization (CPU, sampled)"


def panel_laws(ds: xr.Dataset) -> list[int]:
    """Indices of the laws drawn: a finite paper value and a finite value at some rung
    whose cost was measured."""
    cost = cost_axis(ds)[0]
    out = []
    for b in range(ds.sizes["law"]):
        if not math.isfinite(float(ds["paper_value"].values[b])):
            continue
        vals = ds["value"].values[:, b]
        if any(math.isfinite(v) and math.isfinite(c) and c > 0 for v, c in zip(vals, cost)):
            out.append(b)
    return out


def ladder_figure(ds: xr.Dataset, out: str | Path, formats: Sequence[str] = ("png",),
                  ncols: int = 3) -> list[Path]:
    """Draw the ladder figure of ``ds`` to ``out`` (its suffix replaced per format).

    A ladder with no drawable law (no measured rung yet) gives one panel that says so.
    """
    laws = panel_laws(ds)
    n = max(1, len(laws))
    ncols = min(ncols, n)
    nrows = math.ceil(n / ncols)
    with plt.rc_context(LADDER_RC):
        fig, axes = plt.subplots(nrows, ncols, figsize=(2.4 * ncols, 1.9 * nrows),
                                 squeeze=False)
        flat = axes.ravel()
        if not laws:
            flat[0].text(0.5, 0.5, "no rung measured yet", ha="center", va="center",
                         transform=flat[0].transAxes)
            flat[0].set_axis_off()
        for ax, b in zip(flat, laws):
            _panel(ax, ds, b)
        for ax in flat[len(laws):] if laws else flat[1:]:
            ax.set_axis_off()
        fig.suptitle("granflow fidelity ladder: each law against the rung's measured cost",
                     fontsize=7.5)
        fig.tight_layout(rect=(0, 0, 1, 1 - 0.25 / (1.9 * nrows)))
        target = Path(out)
        paths = style.save_figure(fig, target.parent, target.stem, formats, rc=LADDER_RC)
    return paths


def _panel(ax: plt.Axes, ds: xr.Dataset, b: int) -> None:
    cost, label = cost_axis(ds)
    paper = float(ds["paper_value"].values[b])
    lo, hi = float(ds["band_low"].values[b]), float(ds["band_high"].values[b])
    if math.isfinite(lo) and math.isfinite(hi):
        ax.axhspan(lo, hi, color="C0", alpha=0.12, lw=0, label="paper's band")
    ax.axhline(paper, color="C0", lw=0.8, label="paper")
    for a, rung in enumerate(ds["rung"].values):
        x, y = float(cost[a]), float(ds["value"].values[a, b])
        if not (math.isfinite(x) and x > 0 and math.isfinite(y)):
            continue
        err = float(ds["stderr"].values[a, b])
        if not math.isfinite(err):
            err = float(ds["fit_stderr"].values[a, b])
        per = ds["value_per_seed"].values[a, b]
        per = per[np.isfinite(per)]
        ax.plot(np.full(per.size, x), per, ".", color="0.6", ms=2.5, zorder=2)
        ax.errorbar([x], [y], yerr=[err] if math.isfinite(err) else None, fmt="o", ms=3.5,
                    color="C3", capsize=2, lw=0.8, zorder=3)
        ax.annotate(str(rung), (x, y), xytext=(3, 3), textcoords="offset points",
                    fontsize=5, color="0.25")
    ax.set_xscale("log")
    # 1, 2 and 5 per decade, as plain numbers: a cost range under a decade still has
    # several labelled ticks (decades only gave one); no minor labels to overlap them
    ax.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    drawn = [float(c) for c, v in zip(cost, ds["value"].values[:, b])
             if math.isfinite(c) and c > 0 and math.isfinite(v)]
    if drawn:  # room for the rung labels on either side
        ax.set_xlim(min(drawn) / 2, max(drawn) * 3)
    ax.set_xlabel(label)
    ax.set_ylabel(law_registry.axis_label(str(ds["parameter"].values[b])))
    cond = str(ds["condition"].values[b])
    ax.set_title(cond if len(cond) < 48 else cond[:45] + "...")
    ax.legend(loc="best", fontsize=5)
