"""The vibration-driven regime at θ = 20°, Figs. 8-13: the stresses and φ, the flow
curves and velocity, ξ/d and δ/(βd), the shear rate against T, T(z), the phase-resolved v_y."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import xarray as xr

from granflow.analysis import laws
from granflow.analysis.fitting import FitResult
from granflow.core import paper_values as paper
from granflow.present.figures import style
from granflow.present.figures.common import (
    Fits,
    _arr,
    _band,
    _bulk_bar_note,
    _d,
    _idx,
    _label,
    _num,
    _one,
    _paper_value,
    _scene_fit,
    _spread_note,
    _steady,
    _styles,
    _zkeep,
    _zprof,
    ensemble,
)
from granflow.present.figures.panels import (
    _GUIDE_LOCS,
    _phi_points,
    _shear_panels,
    _stress_panels,
    _velocity_panel,
)
from granflow.present.figures.style import (
    FORMATS,
    MARKERS,
    NO_DATA,
    PAPER_LINE,
    _failed_note,
    _figure,
    _fraction,
    _legend,
    _legend_below,
    _legend_clear,
    _legend_under_figure,
    _log,
    _nodata,
    _panel_tag,
    _point_style,
    _proxies,
)
from granflow.reduce.scaling import (
    shear_rate_scale,
    temperature_scale,
    velocity_scale,
)


def fig08(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits,
          outdir: str | os.PathLike, formats: Sequence[str] = FORMATS) -> list[Path]:
    """θ = 20°: (a) σzz/σxx(z), (b) σzx/σzz(z) with tan 20°, (c) φ(z) for every N and Γ;
    (d) bulk φ against Γ for each N, with bars, φ_max and the paper's <φ>."""
    sweep = ensemble(sweep)
    fig, axes = _figure(2, 2, height=4.6)
    (a, b), (c, dd) = axes
    vib = _idx(sweep, "vibration")
    styles, entries = _styles(sweep, vib) if vib else ({}, [])
    _stress_panels((a, b), sweep, vib, styles,
                   sorted({_num(sweep, s, "theta") for s in vib}) or [20.0])
    _proxies(a, entries)
    c.set_xlabel(r"$\phi$")
    c.set_ylabel(r"$z/d$")
    if not vib:
        _nodata(c)
    for s in vib:
        phi = _arr(sweep, s, "phi")
        z, p = _zprof(sweep, s, phi)
        c.plot(p, z, **styles[s])
        _band(c, sweep, s, "phi", z, color=styles[s]["color"], keep=_zkeep(sweep, s, phi))
    if vib:
        c.set_xlim(0.3, 0.7)
    dd.set_xlabel(r"$\Gamma$")
    dd.set_ylabel(r"$\langle\phi\rangle$")
    pts = [s for s in vib if np.isfinite(_num(sweep, s, "phi_bulk"))]
    if not pts:
        _nodata(dd)
    for s in pts:  # the colours of the profiles (N), told in the legend under the figure
        _phi_points(dd, sweep, [s], "gamma", styles[s]["color"])
    if pts:
        dd.plot([], [], "|", color="0.3", label="(d) " + _bulk_bar_note(sweep))
    dd.axhline(paper.PHI_MAX, ls="--", color="k", lw=0.7,
               label=rf"(d) $\phi_{{max}}$ = {paper.PHI_MAX:g}")
    thetas = sorted({_num(sweep, s, "theta") for s in pts})
    pb = _paper_value("phi_bulk", theta=thetas[0]) if len(thetas) == 1 else None
    if pb is not None:
        dd.axhline(pb, ls="-", color="0.3", **PAPER_LINE, label=f"(d) paper: <φ> = {pb:g}")
    fb = _one(fits, "phi_bulk")
    if fb is not None and not fb.converged:
        _failed_note(dd, "<φ>", fb, y=0.15)
    for ax, t in zip((a, b, c, dd), "abcd"):
        _panel_tag(ax, t)
    _legend(b, loc="lower right")
    fig.tight_layout(pad=0.4)
    _legend_under_figure(fig, a, ncol=3, title=_spread_note(sweep), also=(dd,))
    return style.save_figure(fig, outdir, "fig08", formats)


def fig09(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits,
          outdir: str | os.PathLike, formats: Sequence[str] = FORMATS) -> list[Path]:
    """θ = 20°: (a) σxz/(ρgd)(z), (b) flow curves with the σ ∝ γ̇^{1/2} guide, (c)
    v/√(gd)(z) with the Eq. 7 fits. Colour: N; marker: Γ."""
    sweep = ensemble(sweep)
    fig, axes = _figure(3, 1, height=6.6)
    a, b, c = axes[:, 0]
    vib = _idx(sweep, "vibration")
    styles, entries = _styles(sweep, vib) if vib else ({}, [])
    _shear_panels(a, b, sweep, vib, 0.5, styles)
    _proxies(c, entries)
    _velocity_panel(c, sweep, vib, fits, "eq7", styles)
    _legend_below(c, ncol=3)
    if c.get_legend() is not None and _spread_note(sweep):
        c.get_legend().set_title(_spread_note(sweep), prop={"size": 5.5})
    for ax, t in zip((a, b, c), "abc"):
        _panel_tag(ax, t)
    fig.tight_layout(pad=0.4)
    _legend_clear(b, _GUIDE_LOCS)
    return style.save_figure(fig, outdir, "fig09", formats)


# ------------------------------------------------------------------------------ Fig. 10
#: the Fig. 10 points as the fits store them (dimension ``xi_point``): what a figure needs
#: and the names it accepts for it (a coordinate on ``xi_point`` cannot be named ``gamma``
#: or ``seed`` when the fits Dataset has those names on its ``fit`` or ``seed`` dimensions)
XI_POINT_FIELDS = ("gamma", "seed", "n_paper", "steady", "xi_over_d", "delta_over_beta_d",
                   "xi_over_d_std", "delta_over_beta_d_std")


def xi_points(fits: Fits | None) -> dict[str, np.ndarray] | None:
    """The ξ/d and δ/(βd) points of Fig. 10 stored in the fits (dimension ``xi_point``,
    variables ``xi_over_d`` and ``delta_over_beta_d``, coordinates ``gamma`` and ``seed``,
    optionally ``n_paper``, ``steady`` and the fits' own ``*_std``; each may also be named
    ``xi_point_<name>`` or ``xi_<name>``), or None when the fits have none."""
    if fits is None or "xi_point" not in fits.dims:
        return None
    on = {str(v) for v in fits.variables if fits[v].dims == ("xi_point",)}
    out: dict[str, np.ndarray] = {}
    for want in XI_POINT_FIELDS:
        for name in (want, f"xi_point_{want}", f"xi_{want}"):
            if name in on:
                out[want] = np.asarray(fits[name].values)
                break
    missing = [k for k in ("gamma", "xi_over_d", "delta_over_beta_d") if k not in out]
    if missing:
        raise ValueError(f"fits: dimension xi_point without {', '.join(missing)} "
                         f"(has {', '.join(sorted(on)) or 'nothing'})")
    return out


def _xi_means(pts: dict[str, np.ndarray], key: str) -> list[tuple[float, int, float, float, bool]]:
    """(Γ, N, mean, bar, steady) per (Γ, N) of the stored points ``key``: the mean over the
    seeds and its standard error; with one seed the fit's own std where stored (else none)."""
    g = pts["gamma"].astype(float)
    n = np.nan_to_num(pts["n_paper"].astype(float), nan=0.0) if "n_paper" in pts else \
        np.zeros(g.shape)
    y = pts[key].astype(float)
    std = pts[f"{key}_std"].astype(float) if f"{key}_std" in pts else np.full(g.shape, np.nan)
    st = pts["steady"].astype(bool) if "steady" in pts else np.ones(g.shape, bool)
    out = []
    for gg, nn in sorted({(float(a), float(b)) for a, b in zip(g, n)}):
        m = np.isclose(g, gg) & (n == nn) & np.isfinite(y)
        if not m.any():
            continue
        k = int(m.sum())
        bar = float(np.std(y[m], ddof=1) / math.sqrt(k)) if k > 1 else float(std[m][0])
        out.append((gg, int(nn), float(y[m].mean()), bar, bool(st[m].all())))
    return out


def fig10(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits,
          outdir: str | os.PathLike, formats: Sequence[str] = FORMATS) -> list[Path]:
    """ξ/d (Eq. 7, blue) and δ/(βd) (Eq. 12 with β of Eq. 9, red) against Γ, the points the
    fits stored (:func:`xi_points`: mean ± standard error over seeds), with the power law
    fits and the paper's 1/Γ guide (its scale: δ/(βd) = 1/(κβ) at the Fig. 13 Γ, with the
    paper's κ and Eq. 9's β)."""
    fig, axes = _figure(height=2.6)
    ax = axes[0, 0]
    ax.set_xlabel(r"$\Gamma$")
    ax.set_ylabel(r"$\xi/d$, $\delta/\beta d$")
    pts = xi_points(fits)
    xi = _xi_means(pts, "xi_over_d") if pts else []
    de = _xi_means(pts, "delta_over_beta_d") if pts else []
    ns = sorted({p[1] for p in xi + de})
    for rows, col, dx in ((xi, "tab:blue", 1.0), (de, "tab:red", 1.02)):
        for g, n, y, bar, st in rows:
            ax.errorbar(g * dx, y, yerr=bar if math.isfinite(bar) else None, ms=3.5,
                        **_point_style(st, col, MARKERS[ns.index(n)]))
    if len(ns) > 1 or (ns and ns[0] > 0):
        for k, n in enumerate(ns):
            ax.plot([], [], **_point_style(True, "0.3", MARKERS[k]), label=f"N={n}")
    if xi or de:
        if xi:
            ax.plot([], [], **_point_style(True, "tab:blue"), label=r"$\xi/d$ (Eq. 7)")
        if de:
            ax.plot([], [], **_point_style(True, "tab:red"), label=r"$\delta/\beta d$ (Eq. 12)")
        if not all(p[4] for p in xi + de):
            ax.plot([], [], **_point_style(False, "0.3"), label="not steady")
        seeds = len(set(pts["seed"].tolist())) if "seed" in pts else 1
        if seeds > 1:
            ax.plot([], [], "|", color="0.3", label=f"bars: ± s.e. over {seeds} seeds")
        _log(ax)
        gs = [p[0] for p in xi + de]
        g = np.geomspace(min(gs) * 0.8, max(gs) * 1.2, 20)
        kappa = _paper_value("kappa", theta=20.0, N=paper.FIG13_N, gamma=paper.FIG13_GAMMA)
        if kappa is not None:
            a0 = paper.FIG13_GAMMA / (kappa * paper.EQ9_BETA)
            ax.plot(g, a0 / g, "--", color="k", lw=0.7,
                    label=rf"paper: $\propto 1/\Gamma$, $1/(\kappa\beta)$ at "
                          rf"$\Gamma$ = {paper.FIG13_GAMMA:g} (κ = {kappa:g}, β = "
                          rf"{_fraction(paper.EQ9_BETA)})")
        for key, col in (("xi_power", "tab:blue"), ("delta_power", "tab:red")):
            fp = _one(fits, key, **({"temperature": "total"} if key == "delta_power" else {}))
            if fp is not None and fp.converged:
                ax.plot(g, fp.value("xi_prefactor") * g ** fp.value("xi_exponent"), "-",
                        color=col, lw=0.7, label=laws.law(key).legend(fp))
            else:
                _failed_note(ax, "ξ/d power law" if key == "xi_power" else "δ/(βd) power law",
                             fp, y=0.12 if key == "xi_power" else 0.06)
        f9 = _one(fits, "eq9", temperature="total")
        if not de and (f9 is None or not f9.converged):
            _failed_note(ax, "Eq. 9 β (for δ/βd)", f9, y=0.2)
        # under the axes: inside it covered the points
        _legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
    else:
        vib = [s for s in _idx(ensemble(sweep), "vibration")
               if _num(ensemble(sweep), s, "gamma") > 0]
        _nodata(ax, NO_DATA + ("\n(no ξ/d point stored with the fits)" if vib else ""))
    return style.save_figure(fig, outdir, "fig10", formats)


# ------------------------------------------------------------------------------ Fig. 11
def fig11(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits,
          outdir: str | os.PathLike, formats: Sequence[str] = FORMATS) -> list[Path]:
    """γ̇√(d/g) against T/(gd) on the bulk bins of the vibrated scenes, with the Eq. 9 fits
    for the total T (markers) and the incoherent T (+), and the paper's 1.33 (T/gd)^{2/3}."""
    sweep = ensemble(sweep)
    fig, axes = _figure(height=2.8)
    ax = axes[0, 0]
    ax.set_xlabel(r"$T/gd$")
    ax.set_ylabel(r"$\dot\gamma\sqrt{d/g}$")
    vib = [s for s in _idx(sweep, "vibration") if _num(sweep, s, "gamma") > 0]
    xs = []
    if vib:
        styles, entries = _styles(sweep, vib)
        d = _d(sweep)
        ts, gs = temperature_scale(d), shear_rate_scale(d)
        z = sweep["z_over_d"].values
        inc = False
        for s in vib:
            h = _num(sweep, s, "h_over_d")
            sr = _arr(sweep, s, "shear_rate") / gs
            # the bulk bins Eq. 9 is fitted on
            bed, top = laws.law("eq9").z_margins_d
            band = (z >= bed) & (z <= h - top)
            st = styles[s]
            T = _arr(sweep, s, "T") / ts
            keep = band & np.isfinite(T) & np.isfinite(sr) & (T > 0) & (sr > 0)
            ax.plot(T[keep], sr[keep], linestyle="none", marker=st["marker"], ms=2.5,
                    color=st["color"], markerfacecolor=st["markerfacecolor"])
            xs += list(T[keep])
            if "T_incoherent" in sweep:
                Ti = _arr(sweep, s, "T_incoherent") / ts
                ki = band & np.isfinite(Ti) & np.isfinite(sr) & (Ti > 0) & (sr > 0)
                ax.plot(Ti[ki], sr[ki], linestyle="none", marker="+", ms=2.5,
                        color=st["color"])
                xs += list(Ti[ki])
                inc = inc or bool(ki.any())
        _proxies(ax, entries)
        if inc:
            ax.plot([], [], "+", color="0.3", label="+: incoherent T (same colours)")
    if xs:
        _log(ax)
        x = np.geomspace(min(xs), max(xs), 30)
        ax.plot(x, paper.EQ9_ALPHA * x ** paper.EQ9_BETA, ":", color="0.4", lw=0.8,
                label=rf"paper: ${paper.EQ9_ALPHA:g}\,(T/gd)^{{{_fraction(paper.EQ9_BETA)}}}$")
        for tname, ls, y in (("total", "--", 0.6), ("incoherent", "-.", 0.52)):
            f9 = _one(fits, "eq9", temperature=tname)
            tag = "T" if tname == "total" else "T_inc (+)"
            if f9 is not None and f9.converged:
                ax.plot(x, f9.value("alpha") * x ** f9.value("beta"), ls, color="k", lw=0.9,
                        label=laws.law("eq9").legend(f9, tag=tag))
            else:
                _failed_note(ax, "Eq. 9" if tname == "total" else "Eq. 9 (T_inc)", f9, y=y)
        # under the axes: inside (upper left) it lay over the bins and the fitted lines
        _legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
    else:
        _nodata(ax)
    return style.save_figure(fig, outdir, "fig11", formats)


# ------------------------------------------------------------------------------ Fig. 12
def _eq10_curve(ax, f10: FitResult, h: float, ls: str, color: Any) -> None:
    lo, hi = f10.extra.get("z_window", [0, h])
    zz = np.linspace(float(lo), float(hi), 50)
    ax.plot(f10.value("T0_over_Tmax") * np.exp(-zz / f10.value("ell_over_d")), zz, ls,
            color=color)


def fig12(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits,
          outdir: str | os.PathLike, formats: Sequence[str] = FORMATS) -> list[Path]:
    """T/T_max against z/d for the vibrated scenes with the Eq. 10 fits: the total T
    (markers, lines) and the incoherent T (+, dotted)."""
    sweep = ensemble(sweep)
    fig, axes = _figure(height=2.8)
    ax = axes[0, 0]
    ax.set_xlabel(r"$T/T_{max}$")
    ax.set_ylabel(r"$z/d$")
    vib = [s for s in _idx(sweep, "vibration") if _num(sweep, s, "gamma") > 0]
    styles, entries = _styles(sweep, vib) if vib else ({}, [])
    drawn, inc, inc_fit, tot_fit = False, False, False, False
    y = 0.97
    for s in vib:
        z, T = _zprof(sweep, s, _arr(sweep, s, "T"))
        if not (T > 0).any():
            continue
        T = T / np.nanmax(T)
        st = styles[s]
        h = _num(sweep, s, "h_over_d")
        ax.plot(T, z, linestyle="none", marker=st["marker"], ms=2.5, color=st["color"],
                markerfacecolor=st["markerfacecolor"])
        drawn = True
        if "T_incoherent" in sweep:
            zi, Ti = _zprof(sweep, s, _arr(sweep, s, "T_incoherent"))
            if (Ti > 0).any():
                ax.plot(Ti / np.nanmax(Ti), zi, linestyle="none", marker="+", ms=2.5,
                        color=st["color"])
                inc = True
                fi = _scene_fit(fits, "eq10", sweep, s, temperature="incoherent")
                if fi is not None and fi.converged:
                    _eq10_curve(ax, fi, h, ":", st["color"])
                    inc_fit = True
        f10 = _scene_fit(fits, "eq10", sweep, s, temperature="total")
        if f10 is not None and f10.converged:
            _eq10_curve(ax, f10, h, st["linestyle"], st["color"])
            tot_fit = True
        else:
            _failed_note(ax, f"Eq. 10 ({_label(sweep, s, ('N', 'gamma'))})", f10, y=y,
                         x=0.98, ha="right")
            y -= 0.06
    if drawn:
        _log(ax, y=False)
        _proxies(ax, entries)
        for ok, kw, text in (
                (True, {"marker": "o", "linestyle": "none"}, "markers: total T"),
                (inc, {"marker": "+", "linestyle": "none"}, "+: incoherent T"),
                (tot_fit, {"linestyle": "-"}, "line: Eq. 10 fit, total T"),
                (inc_fit, {"linestyle": ":"}, "dotted: Eq. 10 fit, incoherent T")):
            if ok:
                ax.plot([], [], color="0.3", label=text, **kw)
        _legend_below(ax, ncol=3)
    else:
        _nodata(ax)
    return style.save_figure(fig, outdir, "fig12", formats)


# ------------------------------------------------------------------------------ Fig. 13
def fig13(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits,
          outdir: str | os.PathLike, formats: Sequence[str] = FORMATS) -> list[Path]:
    """v_y/√(gd)(z) (a) at the phases of one period and (b) superposed, with the Eq. 12
    envelope ±γ exp(−κ z/d) and the paper's, for N = 62500 and Γ = 2.13 (or the nearest
    vibrated scene)."""
    sweep = ensemble(sweep)
    fig, axes = _figure(1, 2, height=2.6, sharey=True)
    a, b = axes[0]
    for ax in (a, b):
        ax.set_xlabel(r"$v_y/\sqrt{gd}$")
    a.set_ylabel(r"$z/d$")
    vib = [s for s in _idx(sweep, "vibration") if _num(sweep, s, "gamma") > 0]
    vib = [s for s in vib if np.isfinite(_arr(sweep, s, "vy_phase")).any()]
    if not vib:
        _nodata(a)
        _nodata(b)
        return style.save_figure(fig, outdir, "fig13", formats)
    s = min(vib, key=lambda j: (abs(math.log(int(_num(sweep, j, "n_paper")) / paper.FIG13_N)),
                                abs(_num(sweep, j, "gamma") - paper.FIG13_GAMMA)))
    d = _d(sweep)
    vs = velocity_scale(d)
    z = sweep["z_over_d"].values
    h = _num(sweep, s, "h_over_d")
    keep = (z > 0) & (z <= h)
    vyp = sweep["vy_phase"].sel(scene=s)
    st = _steady(sweep, s)
    ls = "-" if st else "--"
    omega_T = 2 * math.pi
    for k, ph in enumerate(sweep["phase"].values):
        v = np.asarray(vyp.sel(phase=ph).values, float) / vs
        if not np.isfinite(v[keep]).any():
            continue
        frac = ph / omega_T
        a.plot(v[keep], z[keep], ls, marker=MARKERS[k % len(MARKERS)], ms=2.5, color=f"C{k}",
               markerfacecolor=f"C{k}" if st else "none", label=f"t = {frac:.2f} T")
        b.plot(v[keep], z[keep], linestyle="none", marker="o", ms=2, color="0.4",
               markerfacecolor="0.4" if st else "none")
    a.axvline(0, color="0.6", lw=0.5)
    b.plot([], [], linestyle="none", marker="o", ms=2, color="0.4", label="v_y at every phase")
    zz = np.linspace(0, h, 100)
    f12 = _scene_fit(fits, "eq12", sweep, s)
    if f12 is not None and f12.converged:
        env = f12.value("gamma_vy") * np.exp(-f12.value("kappa") * zz)
        b.plot(env, zz, "-", color="k", lw=0.9, label="Eq. 12 fit: " + laws.law("eq12").legend(f12))
        b.plot(-env, zz, "-", color="k", lw=0.9)
    else:
        _failed_note(b, "Eq. 12", f12, y=0.97)
    # the paper's envelope (it states γ and κ, not δ/d = 1/κ)
    pv = {k: _paper_value(k, theta=20.0, N=paper.FIG13_N, gamma=paper.FIG13_GAMMA)
          for k in ("gamma_vy", "kappa")}
    if all(v is not None for v in pv.values()):
        p12 = FitResult("paper eq12", pv, {k: math.nan for k in pv}, True)
        env = p12.value("gamma_vy") * np.exp(-p12.value("kappa") * zz)
        pale = {"color": "firebrick", **PAPER_LINE}
        b.plot(env, zz, "-", label="paper: " + laws.law("eq12").legend(p12) + " (Γ = "
               f"{paper.FIG13_GAMMA:g}, N = {paper.FIG13_N})", **pale)
        b.plot(-env, zz, "-", **pale)
    title = _label(sweep, s, ("theta", "N", "gamma"))
    fig.suptitle(title, fontsize=7, y=1.0)
    for ax, t in zip((a, b), "ab"):
        _panel_tag(ax, t)
    fig.tight_layout(pad=0.4)
    # under the figure, (a)'s phases then (b)'s curves: the profiles reach the top corners,
    # and a legend under each panel ran into the other's
    ha, la = a.get_legend_handles_labels()
    hb, lb = b.get_legend_handles_labels()
    fig.legend(ha + hb, la + lb, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=2,
               fontsize=5.5, handlelength=1.6, frameon=False)
    return style.save_figure(fig, outdir, "fig13", formats)
