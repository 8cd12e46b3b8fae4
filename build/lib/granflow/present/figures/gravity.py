"""The gravity-driven regime, Figs. 3-7: h_stop, the stresses and φ, the velocity and
the flow curves, Γc, the Froude number."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.lines  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from granflow.analysis import laws  # noqa: E402
from granflow.analysis.fit_store import (  # noqa: E402
    froude_of,
    theta_c_of,
)
from granflow.core import paper_values as paper  # noqa: E402
from granflow.present.figures import style  # noqa: E402
from granflow.present.figures.common import (  # noqa: E402
    Fits,
    _arr,
    _band,
    _bulk_bar_note,
    _has_cases,
    _idx,
    _label,
    _largest_n,
    _num,
    _one,
    _paper_fit,
    _paper_value,
    _spread_note,
    _steady,
    _style,
    _styles,
    _zkeep,
    _zprof,
    ensemble,
)
from granflow.present.figures.panels import (  # noqa: E402
    _GUIDE_LOCS,
    _phi_points,
    _shear_panels,
    _stress_panels,
    _velocity_panel,
)
from granflow.present.figures.style import (  # noqa: E402
    FORMATS,
    MARKERS,
    NO_EXPERIMENT,
    PAPER_LINE,
    _failed_note,
    _figure,
    _inset,
    _legend,
    _legend_clear,
    _legend_under_figure,
    _nodata,
    _note,
    _panel_tag,
    _point_style,
    _proxies,
)


def hstop_points(hstop: xr.Dataset | None) -> dict[str, np.ndarray]:
    """The h_stop points a figure draws: ``theta``, ``gamma``, ``lambda_over_d``, ``h``
    (h_stop/d), ``err`` and ``kind`` per point. The "value" cases of one (θ, Γ, λ/d) are
    one point, the mean over their seeds (the ``seed`` coordinate of the case dimension)
    with its standard error (NaN with one seed); every bound stays a point of its own."""
    keys = ("theta", "gamma", "lambda_over_d", "h", "err", "kind")
    if not _has_cases(hstop):
        return {k: np.array([], dtype=str if k == "kind" else float) for k in keys}
    th = hstop["theta"].values.astype(float)
    g = hstop["gamma"].values.astype(float)
    lam = hstop["lambda_over_d"].values.astype(float)
    h = hstop["h_stop_over_d"].values.astype(float)
    kind = np.asarray([str(k) for k in hstop["kind"].values])
    if "seed" not in hstop.coords:
        return dict(zip(keys, (th, g, lam, h, np.full(h.shape, np.nan), kind)))
    rows: list[tuple] = []
    val = kind == "value"
    done: set[tuple] = set()
    for t, gg, ll in zip(th[val], g[val], lam[val]):
        key = (round(t, 9), round(gg, 9), round(ll, 9))
        if key in done:
            continue
        done.add(key)
        m = val & np.isclose(th, t) & np.isclose(g, gg) & np.isclose(lam, ll)
        hs = h[m]
        err = float(np.std(hs, ddof=1) / math.sqrt(hs.size)) if hs.size > 1 else math.nan
        rows.append((t, gg, ll, float(hs.mean()), err, "value"))
    rows += [(t, gg, ll, hh, math.nan, k) for t, gg, ll, hh, k
             in zip(th[~val], g[~val], lam[~val], h[~val], kind[~val])]
    cols = list(zip(*rows)) if rows else [[] for _ in keys]
    return {k: np.asarray(c, dtype=str if k == "kind" else float) for k, c in zip(keys, cols)}


def _plot_hstop(ax: plt.Axes, x: np.ndarray, h: np.ndarray, kinds: np.ndarray, color: str,
                marker: str, label: str, err: np.ndarray | None = None) -> None:
    """Values filled (with their standard error over seeds as a bar, where known); bounds
    open markers with an arrow towards where h_stop lies."""
    val = kinds == "value"
    ax.plot(x[val], h[val], linestyle="none", marker=marker, color=color, label=label)
    if err is not None:
        bar = val & np.isfinite(err)
        if bar.any():
            ax.errorbar(x[bar], h[bar], yerr=err[bar], fmt="none", ecolor=color, elinewidth=0.7,
                        capsize=1.5)
    for kind, sign in (("upper_bound", -1), ("lower_bound", +1)):
        sel = kinds == kind
        if not sel.any():
            continue
        ax.plot(x[sel], h[sel], linestyle="none", marker=marker, markerfacecolor="none",
                color=color, label=f"{label}: {kind.replace('_', ' ')}")
        for xi, hi in zip(x[sel], h[sel]):
            ax.annotate("", xy=(xi, hi * (1.35 if sign > 0 else 0.7)), xytext=(xi, hi),
                        arrowprops={"arrowstyle": "->", "color": color, "lw": 0.7})


# ------------------------------------------------------------------------------ Fig. 3
def fig03(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits,
          outdir: str | os.PathLike, formats: Sequence[str] = FORMATS) -> list[Path]:
    """h_stop/d against tan θ at Γ = 0 and 0.21 with the Eq. 1 fits and the paper's Eq. 1
    curves; inset h_stop/d against θ/θ1."""
    fig, axes = _figure(height=2.8)
    ax = axes[0, 0]
    ax.set_xlabel(r"$\tan\theta$")
    ax.set_ylabel(r"$h_{stop}/d$")
    ins = _inset(ax, [0.56, 0.5, 0.4, 0.45], r"$\theta/\theta_1$", r"$h_{stop}/d$", 6)
    pts = hstop_points(hstop)
    if not pts["h"].size:
        _nodata(ax)
        _nodata(ins, "no data")
    else:
        kinds, gam, lam, theta, h = (pts[k] for k in ("kind", "gamma", "lambda_over_d",
                                                      "theta", "h"))
        wanted = [g for g in paper.FIG3_GAMMAS if np.any(np.isclose(gam, g))]
        others = sorted({round(g, 6) for g in gam} - set(paper.FIG3_GAMMAS))
        groups = wanted if wanted else others[:2]
        hmax = float(np.nanmax(h))
        starts = []
        for k, g in enumerate(groups):
            starts.append(len(ax.get_legend_handles_labels()[0]))
            sel = np.isclose(gam, g) & np.isclose(lam, paper.LAMBDA_OVER_D)
            if not sel.any():
                sel = np.isclose(gam, g)
            c, m = f"C{k}", "os"[k % 2]
            x = np.tan(np.radians(theta[sel]))
            _plot_hstop(ax, x, h[sel], kinds[sel], c, m, f"Γ = {g:g}", pts["err"][sel])
            fit = _one(fits, "eq1", gamma=g, lambda_over_d=paper.LAMBDA_OVER_D) or \
                _one(fits, "eq1", gamma=g)
            if fit is not None and fit.converged:
                t1, t2, L = (fit.value(p) for p in ("theta1_deg", "theta2_deg", "L"))
                tt = np.linspace(t1 + 0.05, max(theta[sel].max(), t1 + 0.1) + 1.0, 200)
                ax.plot(np.tan(np.radians(tt)), laws.flow_rule_hstop(tt, t1, t2, L), "--",
                        color=c, lw=0.9, label=laws.law("eq1").legend(
                            fit, tag=f"Γ = {g:g}", std=False).replace(", θ2", ",\nθ2"))
                v = kinds[sel] == "value"
                ins.plot(theta[sel][v] / t1, h[sel][v], m, color=c, ms=2.5)
            else:
                # in the caption, the whole reason (cut at 45 characters it read
                # "h_stop...)"; in the legend it took a third of the figure)
                _failed_note(ax, f"Eq. 1, Γ = {g:g}", fit)
            # the paper's Eq. 1 at this Γ, over the angles of the data (where h_stop stays
            # within twice the data's): a broad pale line, seen under a fit that follows it
            pf = _paper_fit("eq1", gamma=g)
            if pf is not None:
                t1, t2, L = (pf.value(p) for p in ("theta1_deg", "theta2_deg", "L"))
                tt = np.linspace(max(theta[sel].min(), t1 + 0.05), theta[sel].max(), 200)
                hp = laws.flow_rule_hstop(tt, t1, t2, L)
                inside = np.isfinite(hp) & (hp <= 2 * hmax)
                ax.plot(np.tan(np.radians(tt[inside])), hp[inside], "-", color=c, **PAPER_LINE,
                        label=laws.law("eq1").legend(pf, tag=f"paper, Γ = {g:g}", std=False)
                        .replace(", θ2", ",\nθ2"))
        if not ins.lines:
            _nodata(ins, "θ1 unavailable:\nEq. 1 fit failed")
        ax.set_ylim(bottom=0)
        # one column per Gamma (points, bounds, Eq. 1, paper), padded to the same length so
        # that a column is one Gamma: the legend as wide as the axes
        hs, ls = ax.get_legend_handles_labels()
        cols = [list(zip(hs, ls))[i0:i1] for i0, i1 in zip(starts, [*starts[1:], len(hs)])]
        blank = (matplotlib.lines.Line2D([], [], linestyle="none", marker="none"), "")
        rows = max((len(c) for c in cols), default=0)
        cells = [cell for c in cols for cell in c + [blank] * (rows - len(c))]
        if cells:
            ax.legend(*zip(*cells), fontsize=5.5, handlelength=1.6, loc="upper center",
                      bbox_to_anchor=(0.5, -0.2), ncol=len(groups))
        if ax.get_legend() is not None:
            for t in ax.get_legend().get_texts():
                if "fit failed" in t.get_text():
                    t.set_color("firebrick")
    ax.set_title(NO_EXPERIMENT + "; d/λ = 1/3", fontsize=5.5, loc="left", color="0.3")
    return style.save_figure(fig, outdir, "fig03", formats)


def fig04(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits,
          outdir: str | os.PathLike, formats: Sequence[str] = FORMATS) -> list[Path]:
    """(a) σzz/σxx(z), (b) σzx/σzz(z) for the largest N at each θ; (c) φ(z) at θ = 28° for
    each N (lines Γ = 0, markers Γ = 0.21); (d) bulk φ against θ with the Eq. 2 fit and
    the paper's Eq. 2."""
    sweep = ensemble(sweep)
    fig, axes = _figure(2, 2, height=4.6)
    (a, b), (c, dd) = axes
    grav = _idx(sweep, "gravity", lambda_over_d=paper.LAMBDA_OVER_D)
    nv = [s for s in grav if _num(sweep, s, "gamma") == 0.0] or grav
    sel = []
    for th in sorted({_num(sweep, s, "theta") for s in nv}):
        sel += _largest_n(sweep, [s for s in nv if _num(sweep, s, "theta") == th])[:1]
    st_ab = {s: _style(sweep, s, k) for k, s in enumerate(sel)}
    _stress_panels((a, b), sweep, sel, st_ab, sorted({_num(sweep, s, "theta") for s in sel}))
    for s in sel:
        a.plot([], [], label=_label(sweep, s, ("theta", "N")), **st_ab[s])
    note_a = (f"(a), (b): the paper shows N = {paper.FIG4_N}; the largest N run at each θ is "
              "shown" if sel and any(int(_num(sweep, s, "n_paper")) != paper.FIG4_N
                                     for s in sel) else None)
    # (c)
    c.set_xlabel(r"$\phi$")
    c.set_ylabel(r"$z/d$")
    at28 = [s for s in grav if _num(sweep, s, "theta") == paper.FIG4C_THETA]
    at28 = [s for s in at28 if _num(sweep, s, "gamma") in paper.FIG4C_GAMMAS]
    if not at28:
        _nodata(c)
    ns = sorted({int(_num(sweep, s, "n_paper")) for s in at28})
    for s in at28:
        k = ns.index(int(_num(sweep, s, "n_paper")))
        st = _style(sweep, s, k)
        phi = _arr(sweep, s, "phi")
        z, p = _zprof(sweep, s, phi)
        if _num(sweep, s, "gamma") == 0.0:
            st["marker"] = "none"
        else:
            st["linestyle"] = "none"
        c.plot(p, z, label=_label(sweep, s, ("N", "gamma")), **st)
        _band(c, sweep, s, "phi", z, color=st["color"], keep=_zkeep(sweep, s, phi))
    if at28:
        c.set_xlim(0.3, 0.7)
    # (d)
    dd.set_xlabel(r"$\theta$ (°)")
    dd.set_ylabel(r"$\phi$")
    pts = [s for s in grav if np.isfinite(_num(sweep, s, "phi_bulk"))]
    if not pts:
        _nodata(dd)
    _phi_points(dd, sweep, pts, "theta", "C0")
    if pts:
        dd.plot([], [], **_point_style(True, "C0"), label="(d) DEM")
        dd.plot([], [], "|", color="C0", label="(d) " + _bulk_bar_note(sweep))
    if pts and not all(_steady(sweep, s) for s in pts):
        dd.plot([], [], **_point_style(False, "C0"), label="(d) not steady")
    f2 = _one(fits, "eq2")
    thetas = [_num(sweep, s, "theta") for s in pts]
    if f2 is not None and f2.converged:
        tc = float(f2.extra.get("theta_c_deg", math.nan))
        th = np.linspace(min(tc, *thetas) if pts else tc, max([30.0, *thetas]), 50)
        # on two lines: on one the legend was as wide as the panel
        dd.plot(th, paper.PHI_MAX - f2.value("c3D") * (th - tc), "-", color="k", lw=0.8,
                label="(d) " + laws.law("eq2").legend(f2))
    else:
        _failed_note(dd, "Eq. 2", f2)
    p2, tc_paper = _paper_fit("eq2"), _paper_value("theta1_deg", gamma=0.0)
    if p2 is not None and tc_paper is not None and pts:
        th = np.linspace(tc_paper, max([30.0, *thetas]), 50)
        dd.plot(th, paper.PHI_MAX - p2.value("c3D") * (th - tc_paper), "-", color="0.3",
                **PAPER_LINE, label=f"(d) paper: c3D = {p2.value('c3D'):g}, θc = {tc_paper:g}°")
    for ax, t in zip((a, b, c, dd), "abcd"):
        _panel_tag(ax, t)
        if ax in (b, c):
            _legend(ax, loc="best")
    fig.tight_layout(pad=0.4)
    # (d)'s entries (points, bars, Eq. 2 and the paper's) under the figure too: inside the
    # panel they covered its points wherever they went
    _legend_under_figure(fig, a, ncol=2, title=" ".join(
        t for t in (note_a, _spread_note(sweep)) if t) or None, also=(dd,))
    if note_a and not a.get_legend_handles_labels()[0]:
        _note(a, note_a, y=0.98, va="top")
    return style.save_figure(fig, outdir, "fig04", formats)


def fig05(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits,
          outdir: str | os.PathLike, formats: Sequence[str] = FORMATS) -> list[Path]:
    """(a) v/√(gd)(z) of the gravity scenes with the Eq. 4 (or linear, where it fits better)
    curves; (b) σxz/(ρgd)(z) and (c) flow curves σ–γ̇ at Γ = 0 with the σ ∝ γ̇² guide.
    Colour: θ and N; marker: Γ (:func:`_styles`)."""
    sweep = ensemble(sweep)
    fig, axes = _figure(3, 1, height=6.6)
    a, b, c = axes[:, 0]
    grav = _idx(sweep, "gravity", lambda_over_d=paper.LAMBDA_OVER_D)
    styles, entries = _styles(sweep, grav) if grav else ({}, [])
    _proxies(a, entries)
    _velocity_panel(a, sweep, grav, fits, "eq4", styles)
    nv = [s for s in grav if _num(sweep, s, "gamma") == 0.0]
    _shear_panels(b, c, sweep, nv, 2.0, styles)
    for ax, t in zip((a, b, c), "abc"):
        _panel_tag(ax, t)
    fig.tight_layout(pad=0.4)
    _legend_clear(c, _GUIDE_LOCS)
    # under the figure, not under (a): there the scenes' legend covered (a)'s x label and
    # tight_layout squeezed (a) until its failed-fit notes printed over each other
    _legend_under_figure(fig, a, ncol=3, title=_spread_note(sweep))
    return style.save_figure(fig, outdir, "fig05", formats)


# ------------------------------------------------------------------------------ Fig. 6
def fig06(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits,
          outdir: str | os.PathLike, formats: Sequence[str] = FORMATS) -> list[Path]:
    """h_stop/d against Γ/Γc at θ/θc ≈ 1.05 (Γc from the straight-line fit), with the
    paper's Γc: where its line h0 (1 − Γ/Γc) would reach 0 on this axis."""
    fig, axes = _figure(height=2.5)
    ax = axes[0, 0]
    ax.set_ylabel(r"$h_{stop}/d$")
    f = _one(fits, "gamma_c")
    ok = f is not None and f.converged
    ax.set_xlabel(r"$\Gamma/\Gamma_c$" if ok else r"$\Gamma$ ($\Gamma_c$ unavailable)")
    theta = f.extra.get("theta_deg") if f is not None else None
    pts = hstop_points(hstop)
    if not pts["h"].size or theta is None or not np.isfinite(theta):
        _nodata(ax)
    else:
        sel = np.isclose(pts["theta"], float(theta)) & \
            np.isclose(pts["lambda_over_d"], paper.LAMBDA_OVER_D)
        g, h = pts["gamma"][sel], pts["h"][sel]
        gc = f.value("Gamma_c") if ok else 1.0
        _plot_hstop(ax, g / gc, h, pts["kind"][sel], "C0", "o",
                    f"DEM, θ = {float(theta):g}° (θ/θc = "
                    f"{float(f.extra.get('theta_over_theta_c', math.nan)):.3f})",
                    pts["err"][sel])
        h0 = f.value("h0_over_d") if ok else math.nan
        if ok:
            x = np.linspace(0, 1, 20)
            ax.plot(x, h0 * (1 - x), "--", color="k", lw=0.8,
                    label=laws.law("gamma_c").legend(f, parameters=["Gamma_c"]))
        gc_paper = _paper_value("Gamma_c", **{"theta/theta_c": paper.THETA_C_RATIO})
        if gc_paper is not None:
            xp = gc_paper / gc
            if ok:  # the paper's line through this run's h0
                ax.plot([0, xp], [h0, 0], "-", color="0.3", **PAPER_LINE,
                        label=f"paper: Γc = {gc_paper:g} (DEM), h0 (1 − Γ/Γc)")
            else:
                ax.axvline(xp, ls="-", color="0.3", **PAPER_LINE,
                           label=f"paper: Γc = {gc_paper:g} (DEM)")
        ax.set_ylim(bottom=0)
    if not ok:
        _failed_note(ax, "Γc", f, y=0.85)
    fig.tight_layout(pad=0.4)
    _legend_clear(ax)
    ax.set_title(NO_EXPERIMENT + "; d/λ = 1/3", fontsize=5.5, loc="left", color="0.3")
    return style.save_figure(fig, outdir, "fig06", formats)


# ------------------------------------------------------------------------------ Fig. 7
def fig07(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits,
          outdir: str | os.PathLike, formats: Sequence[str] = FORMATS) -> list[Path]:
    """v_s/√(gh) against h/h_stop^eff with the Eq. 6 fit; inset v/v_s.

    The axis is h/h_stop_NV, the reading of h_stop^eff under which the paper's 0.108 holds
    (``hstop_eff=nv``, docs/explanation/observables.md); the legend also gives β̃ with the
    d/λ factor.
    Scenes left out of the fits (stopped, or h below h_stop_NV) are grey crosses.
    """

    fig, axes = _figure(height=2.8)
    ax = axes[0, 0]
    ax.set_xlabel(r"$h/h_{stop}^{eff}$, $h_{stop}^{eff} = h_{stop,NV}$")
    ax.set_ylabel(r"$v_s/\sqrt{gh}$")
    # clear of the main y axis (its label printed over that spine)
    ins = _inset(ax, [0.15, 0.57, 0.33, 0.37], r"$h/h_{stop}^{eff}$", r"$v/v_s$", 5)
    nv = theta_c_of(fits)
    ft = froude_of(fits)
    grav = _idx(sweep, "gravity")
    if not grav:
        _nodata(ax)
        _nodata(ins, "no data")
    elif nv is None or not nv.converged:
        _nodata(ax, "h_stop^eff unavailable:\nΓ = 0 flow-rule fit failed")
        _nodata(ins, "no data")
    elif ft is None:
        _nodata(ax, "no Eqs. 5-6 table stored with the fits")
        _nodata(ins, "no data")
    else:
        x = ft["h_over_h_stop_nv"].values
        ys, r = ft["surface_froude"].values, ft["v_over_vs"].values
        st = ft["steady"].values.astype(bool)
        out = ~(ft["flowing"].values.astype(bool) & ft["above_h_stop"].values.astype(bool))
        if out.any():
            ax.plot(x[out], ys[out], "x", color="0.6", ms=3,
                    label="left out: stopped or h ≤ h_stop")
            ins.plot(x[out], r[out], "x", color="0.6", ms=2)
        thetas = sorted(set(ft["theta"].values.astype(float)))
        for k, th in enumerate(thetas):
            for s in (True, False):
                m = np.isclose(ft["theta"].values, th) & (st == s) & ~out
                if m.any():
                    lab = f"θ = {th:g}°" + ("" if s else " (not steady)")
                    ax.plot(x[m], ys[m], label=lab, **_point_style(s, f"C{k}", MARKERS[k]))
                    ins.plot(x[m], r[m], ms=2.5, **_point_style(s, f"C{k}", MARKERS[k]))
        fs = _one(fits, "eq6_surface", hstop_eff="nv")
        if fs is not None and fs.converged and np.isfinite(x).any():
            xx = np.linspace(1, max(np.nanmax(x), 1.5), 20)
            ax.plot(xx, fs.value("c_surface") * (xx - 1), "--", color="k", lw=0.8,
                    label=laws.law("eq6_surface").legend(fs))
        else:
            _failed_note(ax, "Eq. 6", fs, y=0.5)
        c_paper = _paper_value("c_surface", hstop_eff="nv")
        if c_paper is not None and np.isfinite(x).any():
            xx = np.linspace(1, max(np.nanmax(x), 1.5), 20)
            ax.plot(xx, c_paper * (xx - 1), "-", color="0.3", **PAPER_LINE,
                    label=f"paper: {c_paper:g} (h/h_stop_NV − 1)")
        r_paper = _paper_value("v_over_vs")
        if r_paper is not None:
            ins.axhline(r_paper, ls="-", color="0.3", **PAPER_LINE)
        for tok, lab in (("nv", "h_stop_NV"), ("nv_x_d_over_lambda", "h_stop_NV d/λ")):
            fb = _one(fits, "eq6_beta", hstop_eff=tok)
            if fb is not None and fb.converged:
                ax.plot([], [], " ", label=f"β̃ = {fb.value('beta_tilde'):.3f} ± "
                        f"{fb.std('beta_tilde'):.3f} on h/{lab}")
        fr = _one(fits, "eq6_ratio")
        if fr is not None and fr.converged:
            ins.axhline(fr.value("v_over_vs"), ls="--", color="k", lw=0.6)
            ax.plot([], [], "--", color="k", lw=0.6,
                    label=f"inset: <v/v_s> = {fr.value('v_over_vs'):.2f}"
                    + (f" (paper {r_paper:g}, pale)" if r_paper is not None else ""))
        # under the axes: inside, its 7 lines lay over the Eq. 6 line and the points
        _legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
    ax.set_title(NO_EXPERIMENT, fontsize=5.5, loc="left", color="0.3")
    return style.save_figure(fig, outdir, "fig07", formats)
