"""Fig. 1 measured: the flow/no-flow phase diagram in (theta, Gamma) of piles of fixed height.

The paper's Fig. 1 is a sketch ("hypothetical phase-diagram"). This figure draws what
``results/phase/phase.nc`` measured: for each pile height h, the vibration-driven boundary
Gamma_a(theta) below theta_c from rest (Gamma_start, filled markers) and from flow (Gamma_stop,
open markers), each point with its bracket (the bar: the largest Gamma probed arrested to the
smallest probed flowing over the realizations) and its realization spread (the small dots: one
per seed); the regions jammed, vibration-driven and gravity-driven shaded; the jamming line
at the same h from the h_stop(theta, Gamma) chains of the sweep (``results/hstop/hstop.nc``:
where h_stop crosses h, and theta_c(h) at Gamma = 0), so that the line runs on through
theta_c; and the paper's Gamma_c = 0.28 at theta/theta_c = 1.05 (Fig. 6, where h_stop vanishes).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from granflow.present.figures import style  # noqa: E402
from granflow.present.figures.style import PHASE_COLORS, PHASE_RC  # noqa: E402
from granflow.present.figures.style import PHASE_SHADE as SHADE  # noqa: E402
from granflow.run.phase import hstop_crossings, theta_c_at  # noqa: E402

#: the paper's Gamma_c (DEM, Fig. 6 caption) and the theta/theta_c it is measured at
PAPER_GAMMA_C = 0.28
PAPER_THETA_OVER_THETA_C = 1.05


def _points(ds: xr.Dataset, h: float, protocol: str) -> list[dict[str, Any]]:
    out = []
    for i in range(ds.sizes.get("point", 0)):
        if float(ds["point_h_over_d"].values[i]) != h or \
                str(ds["point_protocol"].values[i]) != protocol:
            continue
        theta = float(ds["point_theta"].values[i])
        mine = [j for j in range(ds.sizes["chain"])
                if float(ds["h_over_d"].values[j]) == h and float(ds["theta"].values[j]) == theta
                and str(ds["protocol"].values[j]) == protocol]
        seeds = [float(ds["gamma_a"].values[j]) for j in mine
                 if str(ds["kind"].values[j]) in ("value", "zero")]
        bounds = [(str(ds["kind"].values[j]), float(ds["gamma_lo"].values[j]),
                   float(ds["gamma_hi"].values[j])) for j in mine
                  if str(ds["kind"].values[j]) in ("upper_bound", "lower_bound")]
        out.append({"theta": theta, "gamma": float(ds["point_gamma_a"].values[i]),
                    "std": float(ds["point_gamma_a_std"].values[i]),
                    "lo": float(ds["point_gamma_lo"].values[i]),
                    "hi": float(ds["point_gamma_hi"].values[i]), "seeds": seeds,
                    "bounds": bounds})
    return sorted(out, key=lambda p: p["theta"])


def boundary_line(rest: Sequence[dict[str, Any]], flow: Sequence[dict[str, Any]],
                  theta_c: float) -> tuple[np.ndarray, np.ndarray]:
    """The boundary that separates the shaded regions: Gamma_a from rest where measured (else
    from flow), joined to Gamma = 0 at theta_c."""
    by_theta = {p["theta"]: p["gamma"] for p in flow if math.isfinite(p["gamma"])}
    by_theta.update({p["theta"]: p["gamma"] for p in rest if math.isfinite(p["gamma"])})
    pts = sorted((t, g) for t, g in by_theta.items() if t < theta_c)
    pts.append((theta_c, 0.0))
    return np.array([p[0] for p in pts]), np.array([p[1] for p in pts])


def fig01(phase: xr.Dataset, hstop: xr.Dataset | None, outdir: str | Path,
          name: str = "fig01", formats: Sequence[str] = ("png", "pdf")) -> list[Path]:
    """Draw Fig. 1 measured from a phase dataset (and the h_stop chains, when given)."""
    theta_c_cfg = float(phase.attrs.get("theta_c", math.nan))
    heights = sorted({float(h) for h in phase["point_h_over_d"].values}) if \
        phase.sizes.get("point", 0) else []
    with plt.rc_context(PHASE_RC):
        fig, ax = plt.subplots(figsize=(3.5, 2.9))
        thetas = [float(t) for t in phase["theta"].values] if phase.sizes.get("chain") else []
        t_lo = min(thetas + [theta_c_cfg - 6]) - 1
        t_hi = max(thetas + [PAPER_THETA_OVER_THETA_C * theta_c_cfg]) + 1.5
        g_all = [float(g) for g in np.r_[phase["gamma_hi"].values, phase["gamma_a"].values]
                 if math.isfinite(g)] if phase.sizes.get("chain") else []
        g_top = max(g_all + [PAPER_GAMMA_C * 2]) * 1.25
        legend_regions = False
        notes = []
        for k, h in enumerate(heights):
            color = PHASE_COLORS[k % len(PHASE_COLORS)]
            rest, flow = _points(phase, h, "rest"), _points(phase, h, "flow")
            tc = theta_c_at(hstop, h) if hstop is not None else None
            theta_c = tc["theta_c"] if tc else theta_c_cfg
            if k == 0:  # the regions of the first height
                bt, bg = boundary_line(rest, flow, theta_c)
                # shaded from the smallest measured angle on (nothing is said below it)
                grid = np.linspace(bt[0] if bt.size > 1 else t_lo, t_hi, 400)
                line = np.interp(grid, bt, bg, right=0.0)
                ax.fill_between(grid, 0, line, color=SHADE["jammed"], lw=0, label="jammed")
                below = grid <= theta_c
                ax.fill_between(grid, line, g_top, where=below, color=SHADE["vibration-driven"],
                                lw=0, label="vibration-driven")
                ax.fill_between(grid, line, g_top, where=grid >= theta_c,
                                color=SHADE["gravity-driven"], lw=0, label="gravity-driven")
                legend_regions = True
            for pts, marker, face, word, ls in ((rest, "o", color, "from rest", "-"),
                                                (flow, "s", "white", "from flow", "--")):
                vals = [p for p in pts if math.isfinite(p["gamma"])]
                if vals:
                    x = np.array([p["theta"] for p in vals])
                    y = np.array([p["gamma"] for p in vals])
                    err = np.array([[max(p["gamma"] - p["lo"], 0) for p in vals],
                                    [max(p["hi"] - p["gamma"], 0) for p in vals]])
                    ax.errorbar(x, y, yerr=err, fmt=marker, mfc=face, mec=color, ecolor=color,
                                capsize=2, elinewidth=0.7, ls="none", zorder=4,
                                label=f"$\\Gamma_a$ {word}, h = {h:g}d")
                    ax.plot(np.r_[x, theta_c], np.r_[y, 0.0], color=color, ls=ls, lw=0.8,
                            zorder=3)
                    for p in vals:
                        ax.plot([p["theta"]] * len(p["seeds"]), p["seeds"], ".", ms=2,
                                color=color, alpha=0.7, zorder=5)
                for p in pts:  # bounds: a caret at the probed end
                    for kind, lo, hi in p["bounds"]:
                        g = hi if kind == "upper_bound" else lo
                        if math.isfinite(g):
                            ax.plot(p["theta"], g, "v" if kind == "upper_bound" else "^",
                                    color=color, ms=3, zorder=4)
            if hstop is not None:
                cross = hstop_crossings(hstop, h)
                if cross:
                    cx = np.array([c["theta"] for c in cross])
                    cy = np.array([c["gamma"] for c in cross])
                    cerr = np.array([cy - [c["gamma_lo"] for c in cross],
                                     [c["gamma_hi"] for c in cross] - cy])
                    ax.errorbar(cx, cy, yerr=cerr, fmt="D", mfc="white", mec="k", ecolor="k",
                                ms=3, capsize=2, elinewidth=0.6, zorder=6,
                                label=f"$h_{{stop}}(\\theta, \\Gamma)$ = {h:g}d (h_stop chains)")
                if tc:
                    ax.errorbar([tc["theta_c"]], [0.0],
                                xerr=[[tc["theta_c"] - tc["theta_lo"]],
                                      [tc["theta_hi"] - tc["theta_c"]]],
                                fmt="D", color="k", ms=3, capsize=2, zorder=6, clip_on=False,
                                label=f"$\\theta_c$({h:g}d) = {tc['theta_c']:.1f}° "
                                      "(h_stop chains, Γ = 0)")
                else:
                    notes.append(f"h = {h:g}d: no pair of Γ = 0 h_stop chains brackets θc")
        if math.isfinite(theta_c_cfg):
            ax.axvline(theta_c_cfg, color="0.4", lw=0.6, ls=":")
            ax.text(theta_c_cfg, g_top * 0.97, " θc (config)", fontsize=5.5, color="0.3",
                    va="top")
            ax.plot([PAPER_THETA_OVER_THETA_C * theta_c_cfg], [PAPER_GAMMA_C], "*", color="k",
                    ms=7, zorder=7, label="paper: $\\Gamma_c$ = 0.28 at θ/θc = 1.05 "
                    "(h_stop → 0)")
            top = ax.secondary_xaxis("top", functions=(lambda t: t / theta_c_cfg,
                                                       lambda r: r * theta_c_cfg))
            top.set_xlabel("θ / θc")
        if not heights:
            ax.text(0.5, 0.5, "no phase chains", transform=ax.transAxes, ha="center")
        for i, text in enumerate(notes):
            ax.text(0.02, 0.02 + 0.05 * i, text, transform=ax.transAxes, fontsize=5,
                    color="0.3")
        ax.set_xlim(t_lo, t_hi)
        ax.set_ylim(0, g_top)
        ax.set_xlabel("θ (deg)")
        ax.set_ylabel("Γ")
        ax.set_title("Fig. 1 measured", fontsize=8)
        if legend_regions or heights:
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2)
        paths = style.save_figure(fig, outdir, name, formats)
    return paths
