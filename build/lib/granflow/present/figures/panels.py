"""The profile panels both regimes draw: the stress ratios and bulk φ of Figs. 4 and 8,
the velocity, shear stress and flow curves of Figs. 5 and 9."""

from __future__ import annotations

import math
import textwrap
from typing import Any, Sequence

import numpy as np

from granflow.analysis import laws
from granflow.analysis.laws import FLOWING_V_OVER_SQRT_GD
from granflow.present.figures.common import (
    _arr,
    _arrested,
    _band,
    _bulk_spread,
    _d,
    _label,
    _n_scenes,
    _num,
    _ratio,
    _rho,
    _scene_fit,
    _shear,
    _steady,
    _zkeep,
    _zprof,
)
from granflow.present.figures.style import (
    _failed_note,
    _guide_x,
    _log,
    _nodata,
    _note,
    _point_style,
)
from granflow.reduce.scaling import (
    shear_rate_scale,
    stress_scale,
    velocity_scale,
)


# ------------------------------------------------------------------------------ Fig. 4 / 8
def _stress_panels(axs, sweep, idx, styles, tan_lines: Sequence[float]) -> None:
    """(a) σzz/σxx(z) with the isotropic 1, (b) σzx/σzz(z) with tan θ of each angle (dotted);
    the scenes' entries go in (a)'s legend, the reference lines' in (b)'s."""
    ax_a, ax_b = axs
    ax_a.set_xlabel(r"$\sigma_{zz}/\sigma_{xx}$")
    ax_b.set_xlabel(r"$\sigma_{zx}/\sigma_{zz}$")
    for ax in axs:
        ax.set_ylabel(r"$z/d$")
    if not idx:
        _nodata(ax_a)
        _nodata(ax_b)
        return
    for s in idx:
        st = styles[s]
        za, ra = _zprof(sweep, s, _ratio(_arr(sweep, s, "sigma_zz"), _arr(sweep, s, "sigma_xx")))
        zb, rb = _zprof(sweep, s, _ratio(_shear(sweep, s), _arr(sweep, s, "sigma_zz")))
        ax_a.plot(ra, za, **st)
        ax_b.plot(rb, zb, **st)
    ax_a.axvline(1.0, ls="--", color="k", lw=0.7)
    for k, t in enumerate(tan_lines):
        ax_b.axvline(math.tan(math.radians(t)), ls=":", color="0.4", lw=0.7,
                     label=r"$\tan\theta$ (steady flow)" if k == 0 else None)
    ax_b.plot([], [], ls="--", color="k", lw=0.7, label=r"(a): $\sigma_{zz}=\sigma_{xx}$")
    ax_a.set_xlim(0, 2)
    ax_b.set_xlim(0, 1)


def _phi_points(ax, sweep, pts, x_key: str, color: Any, marker: str = "o") -> None:
    """Bulk φ of the scenes ``pts`` against ``x_key`` with their bars (:func:`_bulk_spread`)."""
    for s in pts:
        e = _bulk_spread(sweep, s)
        ax.errorbar(_num(sweep, s, x_key), _num(sweep, s, "phi_bulk"),
                    yerr=e if math.isfinite(e) else None, ms=3.5, elinewidth=0.6, capsize=1.5,
                    **_point_style(_steady(sweep, s), color, marker))


# ------------------------------------------------------------------------------ Fig. 5 / 9
#: characters a line of a failed-fit note in a full-width panel (5 pt): it stays in the axes
_NOTE_CHARS = 80


def _velocity_panel(ax, sweep, idx, fits, key_fit: str, styles) -> None:
    """v/√(gd)(z) of the scenes ``idx`` (markers, their band over seeds) with their Eq. 4
    (Bagnold, or linear where it fits better: dotted) or Eq. 7 fits (lines); the kinds of
    line get legend entries."""
    d = _d(sweep) if _n_scenes(sweep) else 1.0
    vs = velocity_scale(d)
    ax.set_xlabel(r"$v/\sqrt{gd}$")
    ax.set_ylabel(r"$z/d$")
    if not idx:
        _nodata(ax)
        return
    y = 0.97
    kinds: set[str] = set()
    for s in idx:
        st = styles[s]
        vx = _arr(sweep, s, "vx") / vs
        z, v = _zprof(sweep, s, vx)
        ax.plot(v, z, linestyle="none", marker=st["marker"], color=st["color"],
                markerfacecolor=st["markerfacecolor"], ms=2.5)
        _band(ax, sweep, s, "vx", z, scale=vs, color=st["color"], keep=_zkeep(sweep, s, vx))
        h = _num(sweep, s, "h_over_d")
        zz = np.linspace(0, h, 100)
        if key_fit == "eq4":
            bag = _scene_fit(fits, "eq4_bagnold", sweep, s)
            lin = _scene_fit(fits, "eq4_linear", sweep, s)
            better = (bag.extra.get("better") if bag is not None else "none")
            if better == "linear" and lin is not None and lin.converged:
                ax.plot(lin.value("b_linear") * zz + lin.value("v0_linear"), zz, ":",
                        color=st["color"])
                kinds.add("linear")
            elif bag is not None and bag.converged:
                ax.plot(laws.bagnold_profile(zz, bag.value("a_bagnold"), h), zz,
                        st["linestyle"], color=st["color"])
                kinds.add("eq4")
            else:
                y -= 0.055 * _failed_note(ax, "Eq. 4" + f" ({_label(sweep, s)})", bag, y=y,
                                          wrap_at=_NOTE_CHARS)
        else:
            f7 = _scene_fit(fits, "eq7", sweep, s)
            if f7 is not None and f7.converged:
                ax.plot(laws.exponential_profile(zz, f7.value("vs_over_sqrt_gd"),
                                                 f7.value("xi_over_d"), h), zz,
                        st["linestyle"], color=st["color"])
                kinds.add("eq7")
            elif _num(sweep, s, "gamma") > 0:
                y -= 0.055 * _failed_note(ax, "Eq. 7" + f" ({_label(sweep, s, ('N', 'gamma'))})",
                                          f7, y=y, wrap_at=_NOTE_CHARS)
    for kind, text, ls in (("eq4", "line: Eq. 4 (Bagnold) fit", "-"),
                           ("linear", "dotted: linear fit (fits better)", ":"),
                           ("eq7", "line: Eq. 7 fit", "-")):
        if kind in kinds:
            ax.plot([], [], ls, color="0.3", label=text)
    if y < 0.97:  # room above the profiles for the notes (they printed over the profiles)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, lo + (hi - lo) / max(y - 0.03, 0.3))


#: where the flow curves' guide legend may go, in order (the curves rise to the right)
_GUIDE_LOCS = ("lower right", "upper left", "lower left", "upper right")


def _shear_panels(ax_s, ax_f, sweep, idx, guide_power: float, styles) -> None:
    """σ/(ρgd)(z) (with its band over seeds) and the flow curves σ–γ̇ of the scenes ``idx``
    with the σ ∝ γ̇^n guide. A scene that does not flow (:func:`_arrested`) is left out of
    the flow curves, and named on the panel: its shear rate, decades below the flowing
    scenes', stretched the log axis over 6 decades."""
    ax_s.set_xlabel(r"$\sigma/\rho g d$")
    ax_s.set_ylabel(r"$z/d$")
    ax_f.set_xlabel(r"$\dot\gamma\sqrt{d/g}$")
    ax_f.set_ylabel(r"$\sigma/\rho g d$")
    if not idx:
        _nodata(ax_s)
        _nodata(ax_f)
        return
    d = _d(sweep)
    ss, gs = stress_scale(d, _rho(sweep)), shear_rate_scale(d)
    xs, ys, still = [], [], []
    zz = sweep["z_over_d"].values
    for s in idx:
        st = styles[s]
        sg = _shear(sweep, s) / ss
        z, sp = _zprof(sweep, s, sg)
        ax_s.plot(sp, z, ms=2.5, **st)
        _band(ax_s, sweep, s, "sigma_xz", z, scale=ss, color=st["color"],
              keep=_zkeep(sweep, s, sg))
        if _arrested(sweep, s):
            still.append(s)
            continue
        h = _num(sweep, s, "h_over_d")
        sr = _arr(sweep, s, "shear_rate") / gs
        keep = (zz > 0) & (zz <= h) & np.isfinite(sr) & np.isfinite(sg) & (sr > 0) & (sg > 0)
        ax_f.plot(sr[keep], sg[keep], linestyle="none", marker=st["marker"], ms=2.5,
                  color=st["color"], markerfacecolor=st["markerfacecolor"])
        xs += list(sr[keep])
        ys += list(sg[keep])
    if still:
        names = "; ".join(_label(sweep, s) for s in still)
        _note(ax_f, "\n".join(textwrap.wrap(
            f"not flowing (v < {FLOWING_V_OVER_SQRT_GD:g}√(gd)), not drawn: {names}", 60)),
            y=0.98, va="top")
    if xs:
        _log(ax_f)
        guide = _guide_x(xs, ys, guide_power)
        if guide is not None:
            ax_f.plot(*guide, "--", color="k", lw=0.7,
                      label=rf"$\sigma\propto\dot\gamma^{{{guide_power:g}}}$ (guide)")
        # its legend: _legend_clear(ax_f, ...) once the figure's layout is final
    elif not still:
        _nodata(ax_f, "no point with σ > 0 and γ̇ > 0")
