"""The ablation study's figure: each law's value per variant against the paper's."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Sequence

from granflow.present.figures import style
from granflow.present.figures.style import (
    _figure,
    _nodata,
)


def ablation_figure(rows: Sequence[dict[str, Any]], path: str | os.PathLike) -> Path:
    """One panel per law of the ablation table: each variant's value with its standard
    error (over realizations, column ``stderr_realizations``, where there are several; else
    the fit's own ``std``), the paper's value as a dashed line; a failed fit is marked,
    never drawn as a bar.

    ``rows`` are those of :func:`granflow.studies.ablation.variant_rows` (fits.csv rows with a
    ``variant`` column); ``path`` is the PNG written.
    """
    laws: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for row in rows:
        cond = row["condition"]
        for short in ("N=", "lambda_over_d="):  # the panel title: the law, not the scene
            cond = ", ".join(p for p in cond.split(", ") if not p.startswith(short))
        laws.setdefault((row["parameter"], cond), []).append(row)
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    n = max(len(laws), 1)
    ncols = 3
    nrows = math.ceil(n / ncols)
    fig, axes = _figure(nrows, ncols, height=1.9 * nrows)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    if not laws:
        _nodata(axes[0, 0], "no ablation rows")
    for ax, ((param, cond), group) in zip(axes.ravel(), laws.items()):
        by = {r["variant"]: r for r in group}
        for k, vid in enumerate(variants):
            r = by.get(vid)
            if r is None or r["value"] == "":
                ax.text(k, 0.0, "failed" if r is not None else "n/a", rotation=90, fontsize=5,
                        ha="center", va="bottom", transform=ax.get_xaxis_transform())
                continue
            # the spread over realizations where fits.csv has one, else the fit's own error
            err = r.get("stderr_realizations") or r.get("std") or 0.0
            ax.errorbar([k], [float(r["value"])], yerr=[float(err)], fmt="o", ms=3,
                        color=f"C{k}", capsize=2)
        paper = next((float(r["paper_value"]) for r in group if r["paper_value"] != ""), None)
        if paper is not None:
            ax.axhline(paper, ls="--", lw=0.8, color="k", label="paper")
        ax.set_xticks(range(len(variants)), variants, rotation=60, fontsize=5, ha="right")
        ax.set_title(f"{param}\n{cond}", fontsize=5.5)
    return style.save_figure(fig, Path(path).parent, Path(path).stem, formats=("png",))[0]
