"""The paper's figures by name: :data:`FIGURES` (with their regime), what each needs from a
study's grid (:data:`NEEDS`), the registered laws' own figures, the captions
(:data:`CAPTIONS`) and :func:`make_all`, which draws them."""

from __future__ import annotations

import os
import textwrap
from pathlib import Path
from typing import Any, Callable, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from granflow.analysis import applicable, laws  # noqa: E402
from granflow.analysis.fit_store import (  # noqa: E402
    fit_at,
    select_fits,
)
from granflow.core import paper_values as paper  # noqa: E402
from granflow.present.figures import style  # noqa: E402
from granflow.present.figures.common import (  # noqa: E402
    Fits,
    Pairs,
    _as_dataset,
    _idx,
    _num,
    _paper_value,
    ensemble,
)
from granflow.present.figures.gravity import (  # noqa: E402
    fig03,
    fig04,
    fig05,
    fig06,
    fig07,
)
from granflow.present.figures.style import (  # noqa: E402
    FORMATS,
    NOT_FED,
    RC,
    _failed_note,
    _figure,
    _fraction,
    _legend_below,
    _nodata,
)
from granflow.present.figures.vibration import (  # noqa: E402
    fig08,
    fig09,
    fig10,
    fig11,
    fig12,
    fig13,
)

# ------------------------------------------------------------------------------ all
FIGURES: dict[str, tuple[str, Callable[..., list[Path]]]] = {
    "fig03": ("gravity-driven regime", fig03), "fig04": ("gravity-driven regime", fig04),
    "fig05": ("gravity-driven regime", fig05), "fig06": ("gravity-driven regime", fig06),
    "fig07": ("gravity-driven regime", fig07), "fig08": ("vibration-driven regime", fig08),
    "fig09": ("vibration-driven regime", fig09), "fig10": ("vibration-driven regime", fig10),
    "fig11": ("vibration-driven regime", fig11), "fig12": ("vibration-driven regime", fig12),
    "fig13": ("vibration-driven regime", fig13),
}


def law_figure(key: str, sweep: xr.Dataset | None, hstop: xr.Dataset | None,
               fits: Fits | Pairs | None, outdir: str | os.PathLike,
               formats: Sequence[str] = FORMATS) -> list[Path]:
    """The figure of a registered law that none of the paper's figures draws: the law's
    curve (its ``model`` over ``x_range``) for each converged fit, labelled with the
    registry's legend and the fit's condition; a failed fit says so. Written as
    ``outdir/<law.figure>.png``."""
    law = laws.law(key)
    fig, axes = _figure(height=2.6)
    ax = axes[0, 0]
    ax.set_title(f"{law.equation}: {law.description}", fontsize=6, loc="left")
    got = select_fits(_as_dataset(fits), key)
    y = 0.97
    x = np.linspace(*law.x_range, 100)
    for k in range(got.sizes["fit"]):
        f, cond = fit_at(got, k), str(got["condition"].isel(fit=k).values)
        if f.converged and law.model is not None:
            ax.plot(x, law.model(x, **f.params), "-", color=f"C{k % 10}",
                    label=f"{law.legend(f)} [{cond}]")
        elif not f.converged:
            _failed_note(ax, f"{law.equation} [{cond}]", f, y=y)
            y -= 0.06
    if not got.sizes["fit"]:
        _nodata(ax, f"no {law.equation} fit")
    _legend_below(ax)
    return style.save_figure(fig, outdir, law.figure or key, formats)


def figures_of_laws() -> dict[str, str]:
    """{figure name: law key} of the registered laws drawn by :func:`law_figure`."""
    return {(lw.figure or lw.key): lw.key for lw in laws.extra_laws()
            if (lw.figure or lw.key) not in FIGURES}


#: what each of the paper's figures needs from a study's grid (:func:`figures_fed_by`)
NEEDS: dict[str, str] = {
    "fig03": "h_stop chains at 2 angles or more at one (Γ, d/λ)",
    "fig04": "gravity-driven scenes",
    "fig05": "gravity-driven scenes at d/λ = 1/3",
    "fig06": "h_stop chains at two Γ or more and 3 cases or more at one angle (d/λ = 1/3)",
    "fig07": "2 gravity-driven scenes or more and h_stop chains at Γ = 0 at 4 angles or more",
    "fig08": "vibration-driven scenes",
    "fig09": "vibration-driven scenes",
    "fig10": "vibrated scenes (Γ > 0) at two Γ or more, 3 scenes or more at one angle",
    "fig11": "vibrated scenes (Γ > 0) of the vibration-driven regime",
    "fig12": "vibrated scenes (Γ > 0) of the vibration-driven regime",
    "fig13": "vibrated scenes (Γ > 0) of the vibration-driven regime",
}


def _fed(sweep: xr.Dataset | None, hstop: xr.Dataset | None) -> dict[str, bool]:
    """Whether the grid of ``sweep`` (its scenes' coordinates) and ``hstop`` (its cases')
    feeds each paper figure (:data:`NEEDS`: what the figure's laws need, as
    :mod:`granflow.analysis.applicable` decides for the fits); data values are not looked
    at."""
    grav_all = _idx(sweep, "gravity")
    grav = _idx(sweep, "gravity", lambda_over_d=paper.LAMBDA_OVER_D)
    vib = _idx(sweep, "vibration")
    vibg = [s for s in vib if _num(sweep, s, "gamma") > 0]
    groups = applicable.flow_rule_groups(hstop)
    eq1 = [k for k, n in groups.items() if n >= applicable.need("eq1")]
    curve = [k for k, n in groups.items() if n >= 2]  # a flow rule's points, if not its fit
    n_g, n_cases = applicable.largest_gamma_set(hstop, paper.LAMBDA_OVER_D)
    by_theta: dict[float, list[str]] = {}
    for s in vibg:
        by_theta.setdefault(round(_num(sweep, s, "theta"), 9), []).append(s)
    power = any(len({round(_num(sweep, s, "gamma"), 9) for s in group}) >= 2
                and len(group) >= applicable.need("xi_power") for group in by_theta.values())
    return {"fig03": bool(curve), "fig04": bool(grav_all), "fig05": bool(grav),
            "fig06": n_g >= 2 and n_cases >= applicable.need("gamma_c"),
            "fig07": len(grav_all) >= applicable.need("eq5") and any(g == 0 for g, _ in eq1),
            "fig08": bool(vib), "fig09": bool(vib), "fig10": power, "fig11": bool(vibg),
            "fig12": bool(vibg), "fig13": bool(vibg)}


def figures_fed_by(sweep: xr.Dataset | None, hstop: xr.Dataset | None,
                   fits: Fits | Pairs | None = None) -> list[str]:
    """The figures a study's grid feeds: the paper's figures for which ``sweep`` and
    ``hstop`` hold the scenes and chains one of their panels needs (:data:`NEEDS`, decided
    on the coordinates alone, so the planned grid of :func:`grid_datasets` will do), then
    the registered laws' own figures (:func:`figures_of_laws`; with ``fits``: only those
    whose law has a fit). In :data:`FIGURES`' order."""
    fed = _fed(sweep, hstop)
    out = [name for name in FIGURES if fed[name]]
    extra = figures_of_laws()
    ds = None if fits is None else _as_dataset(fits)
    for name, key in extra.items():
        if ds is None or select_fits(ds, key).sizes["fit"]:
            out.append(name)
    return out


def grid_datasets(points: Sequence[Any], cases: Sequence[Any] = ()
                  ) -> tuple[xr.Dataset | None, xr.Dataset | None]:
    """The planned grid as the (data-less) datasets :func:`figures_fed_by` reads: ``points``
    (:class:`granflow.model.sweep.ScenePoint`-like: ``name``, ``regime``, ``theta``,
    ``n_paper``, ``gamma``, ``lambda_over_d``) as a sweep of scenes with those coordinates,
    ``cases`` (:class:`granflow.model.sweep.HStopCase`-like: ``theta``, ``gamma``,
    ``lambda_over_d``) as an h_stop dataset; None for an empty list. A point or case listed
    more than once (once per seed) counts once."""
    by_name = {str(getattr(p, "name", f"scene{k}")): p for k, p in enumerate(points)}
    points = list(by_name.values())
    cases = list({tuple(float(getattr(c, k)) for k in ("theta", "gamma", "lambda_over_d")): c
                  for c in cases}.values())
    sweep = hstop = None
    if points:
        sweep = xr.Dataset(
            {"steady": ("scene", np.ones(len(points), int))},
            coords={"scene": list(by_name),
                    "regime": ("scene", [str(p.regime) for p in points]),
                    **{k: ("scene", [float(getattr(p, k)) for p in points])
                       for k in ("theta", "n_paper", "gamma", "lambda_over_d")}})
    if cases:
        hstop = xr.Dataset(coords={k: ("case", [float(getattr(c, k)) for c in cases])
                                   for k in ("theta", "gamma", "lambda_over_d")})
    return sweep, hstop


def not_fed_figure(name: str, outdir: str | os.PathLike,
                   formats: Sequence[str] = FORMATS) -> list[Path]:
    """Figure ``name`` as one statement: this study's grid does not feed it (it needs
    :data:`NEEDS`)."""
    fig, axes = _figure(height=1.2)
    ax = axes[0, 0]
    ax.set_axis_off()
    ax.text(0.5, 0.5, "\n".join(textwrap.wrap(
        f"{name}: {NOT_FED}; it needs {NEEDS[name]}.", 60)), transform=ax.transAxes,
        ha="center", va="center", fontsize=7, color="0.3")
    return style.save_figure(fig, outdir, name, formats)


def make_all(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits | Pairs | None,
             outdir: str | os.PathLike, names: Sequence[str] | None = None,
             formats: Sequence[str] = FORMATS) -> list[Path]:
    """Every figure (or those in ``names``) in ``formats``, the paper's and those of the
    registered laws (:func:`figures_of_laws`); returns the written paths. A paper figure
    the grid does not feed (:func:`figures_fed_by`) is one statement that says so
    (:func:`not_fed_figure`), not panels of "no data"."""
    fits = _as_dataset(fits)
    sweep = ensemble(sweep)
    extra = figures_of_laws()
    fed = _fed(sweep, hstop)
    paths: list[Path] = []
    for name in names or [*FIGURES, *extra]:
        with plt.rc_context(RC):
            if name in FIGURES and not fed[name]:
                paths += not_fed_figure(name, outdir, formats)
            elif name in FIGURES:
                paths += FIGURES[name][1](sweep, hstop, fits, outdir, formats)
            elif name in extra:
                paths += law_figure(extra[name], sweep, hstop, fits, outdir, formats)
            else:
                raise ValueError(f"unknown figure {name!r}; known: "
                                 f"{', '.join([*FIGURES, *extra])}")
    return paths


_GC_DEM = _paper_value("Gamma_c", **{"theta/theta_c": paper.THETA_C_RATIO})
_GC_EXP = _paper_value("Gamma_c", **{"theta/theta_c": paper.THETA_C_RATIO, "experiment": True})
_G3 = " and ".join(f"{g:g}" for g in paper.FIG3_GAMMAS)

#: each figure's caption: what the paper's figure shows, and what this run's figure shows
#: (the report's captions, workflow/report/figure.rst, are made from it: caption_rst)
CAPTIONS: dict[str, tuple[str, str]] = {
    "fig02": ("Typical snapshots, filled and empty box, 3D and bottom views, on the 20d x 100d "
              "base; rough bed dark (diameter lambda), flowing beads light; d/lambda = 1/3, "
              "H/d ~ 25 (N = 62500).",
              "The last kept atom snapshot of one scene of this run on the preset's base "
              "(granflow fig02 SCENE): (a) filled box, (b) the bed alone, (c) seen from below."),
    "fig03": (f"h_stop/d against tan(theta) at Gamma = {_G3} with the Eq. 1 fits (dashed); "
              "inset h_stop/d against theta/theta_1 with the experiments of Gaudel et al. "
              "(2016).",
              "The h_stop chains of this run (open markers: bounds, the bisection did not "
              "close; bars: standard error over seeds) and their Eq. 1 fits, with the paper's "
              "Eq. 1 (pale); the experimental points are not available."),
    "fig04": (f"Gravity regime, N = {paper.FIG4_N}: sigma_zz/sigma_xx and sigma_xz/sigma_zz "
              "against z/d for several theta; phi(z) at 28 deg for several N; phi against theta "
              "with the Eq. 2 fit.",
              "The same profiles of this run's steady gravity scenes (N on the preset's base, "
              "the paper's N in the labels), its Eq. 2 fit and the paper's (pale); bulk phi "
              "bars: s.d. of phi(z) over the bulk bins, or the standard error over seeds."),
    "fig05": ("Gravity regime: velocity profiles with Bagnold fits (Eq. 4, a linear fit for "
              "N = 12500), sigma_xz profiles and the flow curves sigma against the shear rate.",
              "This run's gravity scenes (colour: theta and N; marker: Gamma) with their Eq. 4 "
              "fits; unsteady scenes drawn open; scenes that do not flow are named in (c), "
              "not drawn."),
    "fig06": ("h_stop/d against Gamma/Gamma_c at theta/theta_c = "
              f"{paper.THETA_C_RATIO:g}, DEM (Gamma_c = {_GC_DEM:g}) "
              f"and experiments (Gamma_c = {_GC_EXP:g}).",
              "This run's h_stop chains at the theta nearest 1.05 theta_c and the fitted "
              "Gamma_c, with the paper's (pale); no experimental points."),
    "fig07": ("Froude number v_s/sqrt(gh) against h/h_stop^eff with the Eq. 6 fit; inset "
              "v/v_s.",
              "This run's steady flowing scenes against both h_stop^eff definitions, with "
              "both beta_tilde fits, and the paper's Eq. 6 (pale)."),
    "fig08": ("Vibration regime, theta = 20 deg: stress ratios and phi profiles for several "
              "N and Gamma; bulk phi against Gamma.",
              "The same profiles of this run's vibrated scenes (colour: N; marker: Gamma); "
              "bulk phi with bars, phi_max and the paper's <phi> (pale)."),
    "fig09": ("Vibration regime, theta = 20 deg: sigma_xz profiles, flow curves (guide "
              "sigma ~ shear rate^1/2) and velocity profiles with Eq. 7 exponential fits.",
              "This run's vibrated scenes with their Eq. 7 fits."),
    "fig10": ("xi/d (Eq. 7, blue) and delta/(beta d) (Eq. 12, red) against Gamma at 20 deg, "
              "with the 1/Gamma guide.",
              "The xi/d and delta/(beta d) points of this run's analysis (mean and standard "
              "error over seeds), the fitted power laws and the paper's 1/Gamma guide, "
              f"scaled by its kappa at Gamma = {paper.FIG13_GAMMA:g} and beta = "
              f"{_fraction(paper.EQ9_BETA)}."),
    "fig11": ("Local shear rate sqrt(d/g) against T/(gd) at 20 deg; the power law "
              f"{paper.EQ9_ALPHA:g} (T/gd)^({_fraction(paper.EQ9_BETA)}) (Eq. 9).",
              "This run's bulk bins with the Eq. 9 fits on both temperatures (total and "
              "about the phase-resolved mean)."),
    "fig12": ("T/T_max against z/d at 20 deg for several N and Gamma with the Eq. 10 fits.",
              "This run's vibrated scenes with their Eq. 10 fits (a scene not steady is not "
              "fitted)."),
    "fig13": (f"v_y/sqrt(gd) against z/d at 20 deg, N = {paper.FIG13_N}, Gamma = "
              f"{paper.FIG13_GAMMA:g}: (a) at four "
              "times of one period, (b) superposed, with the exponential envelope of Eq. 12.",
              "The phase-resolved v_y of this run's scene nearest to that one, with its "
              "Eq. 12 envelope and the paper's (pale)."),
}


def caption(name: str) -> str:
    """One line: "Paper: ... This run: ..." for figure ``name`` ('' if unknown)."""
    if name not in CAPTIONS:
        return ""
    paper, run = CAPTIONS[name]
    return f"Paper: {paper} This run: {run}"


def caption_rst() -> str:
    """The report's figure caption (reStructuredText with Jinja on the ``fig`` wildcard)."""
    lines = ["{% set fig = snakemake.wildcards.fig %}"]
    for k, name in enumerate(n for n in CAPTIONS if n != "fig02"):
        lines.append(("{% if" if k == 0 else "{% elif") + f" fig == '{name}' %}}")
        lines.append(f"**{name}.** " + caption(name))
    lines += ["{% else %}", "Figure {{ fig }}.", "{% endif %}"]
    return "\n".join(lines) + "\n"
