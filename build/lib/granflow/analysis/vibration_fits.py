"""The fits of the vibration-driven regime on the sweep dataset, per tilt angle: the bulk
packing fraction (Fig. 8d), per scene Eq. 7 (with and without slip), Eq. 10 (both
temperatures) and Eq. 12, then Eq. 9 over the scenes and Fig. 10's power laws.

Eqs. 9 and 10 read the bulk bins (the registry's margins from the bed and the free surface);
Fig. 10 leaves out the paper's N = 37500 when other N exist; δ/(βd) uses β of Eq. 9.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Sequence

import numpy as np
import xarray as xr

from granflow.analysis import applicable, fits, laws
from granflow.analysis.applicable import PREFIX as NA
from granflow.analysis.fit_store import Pair
from granflow.analysis.fit_tags import (
    excluded_scene,
    grid_too_small,
    not_made,
    renamed,
    tag_fit,
    with_exclusions,
)
from granflow.analysis.fitting import FitResult, failed
from granflow.analysis.sweep_scenes import (
    condition_of,
    profile_of,
    scene_meta,
    scenes_of,
    split_steady,
    values_at,
)
from granflow.analysis.vy_envelope import fit_vy_envelope_clear
from granflow.core import paper_values as paper
from granflow.core.paper_values import Condition
from granflow.reduce.scaling import shear_rate_scale, temperature_scale, velocity_scale

#: the two granular temperatures: (condition token, sweep variable)
TEMPERATURES = (("total", "T"), ("incoherent", "T_incoherent"))
#: the bulk bins of Eqs. 9 and 10 (the registry's margins from the bed and the free surface)
EQ10_BED_MARGIN_D, EQ10_SURFACE_MARGIN_D = laws.law("eq10").z_margins_d


def _bulk_phi_fit(sweep: xr.Dataset, use: Sequence[str]) -> FitResult:
    """Fig. 8d: the mean bulk φ of the scenes ``use`` with its standard error."""
    name = laws.law("phi_bulk").name
    phis = values_at(sweep, "phi_bulk", use)
    phis = phis[np.isfinite(phis)]
    if phis.size < 2:
        return failed(name, ["phi_bulk"], f"too few points: {phis.size} scene(s) with a bulk "
                      "phi, need at least 2", phis.size)
    return FitResult(name=name, params={"phi_bulk": float(phis.mean())},
                     stds={"phi_bulk": float(phis.std(ddof=1) / math.sqrt(phis.size))},
                     converged=True, n_points=int(phis.size),
                     extra={"space": "linear", "n_free": 1})


def _temperature_fit(sweep: xr.Dataset, i: str, var: str, H: float) -> FitResult:
    """Eq. 10 of scene i on its bulk bins for the temperature ``var``."""
    if var not in sweep:
        return not_made("eq10", f"no {var} in the sweep dataset (made before granflow had it: "
                        "re-reduce the scenes)")
    zt, T = profile_of(sweep, i, var, zmin=EQ10_BED_MARGIN_D, zmax=H - EQ10_SURFACE_MARGIN_D,
                       strict_min=False)
    f10 = fits.fit_temperature_decay(zt, T)
    return dataclasses.replace(f10, extra={**f10.extra, "z_window": [
        EQ10_BED_MARGIN_D, H - EQ10_SURFACE_MARGIN_D]})


def _envelope_fit(sweep: xr.Dataset, i: str, H: float) -> FitResult:
    """Eq. 12 of scene i: the v_y envelope over 0 < z <= h, clear of its noise floor."""
    vyp = sweep["vy_phase"].sel(scene=i) / velocity_scale(float(sweep.attrs["d"]))
    vyp = vyp.dropna("phase", how="all").transpose("phase", "z")
    zz = sweep["z_over_d"].values
    keep = (zz > 0) & (zz <= H)
    return fit_vy_envelope_clear(vyp.isel(z=np.flatnonzero(keep)).values
                                      if vyp.sizes["phase"] else
                                      np.empty((0, keep.sum())), zz[keep])


def _vibrated_scene_fits(sweep: xr.Dataset, i: str, include_unsteady: bool
                         ) -> tuple[list[Pair], dict[str, FitResult] | None]:
    """Eq. 7 (with and without slip), Eq. 10 (both temperatures) and Eq. 12 of scene i;
    the fits by key (None for a scene left out)."""
    m = scene_meta(sweep, i)
    c = condition_of(m)
    if not m["steady"] and not include_unsteady:
        out = [excluded_scene(k, c, m) for k in ("eq7", "eq7_slip")]
        out += [excluded_scene("eq10", c.with_items(T=tname), m, temperature=tname)
                for tname, _ in TEMPERATURES]
        return out + [excluded_scene("eq12", c, m)], None
    H = m["h_over_d"]
    z, v = profile_of(sweep, i, "vx")
    v = v / velocity_scale(float(sweep.attrs["d"]))
    rng = {"z_window": [float(z.min()) if z.size else math.nan, H]}
    f7 = fits.fit_exponential_profile(z, v, H)
    f7s = fits.fit_exponential_profile_slip(z, v, H)
    per = {"eq7": dataclasses.replace(f7, extra={**f7.extra, **rng}),
           "eq7_slip": dataclasses.replace(f7s, extra={**f7s.extra, **rng}),
           "eq12": _envelope_fit(sweep, i, H)}
    out = [(c, tag_fit(per[k], k, scene=m["scene"], H_over_d=H)) for k in ("eq7", "eq7_slip")]
    for tname, var in TEMPERATURES:
        out.append((c.with_items(T=tname), tag_fit(_temperature_fit(sweep, i, var, H), "eq10",
                                                   scene=m["scene"], H_over_d=H,
                                                   temperature=tname)))
    out.append((c, tag_fit(per["eq12"], "eq12", scene=m["scene"], H_over_d=H)))
    return out, per


def _eq9_fit(sweep: xr.Dataset, use: Sequence[str], var: str, tname: str,
             info: dict[str, Any]) -> FitResult:
    """Eq. 9 over the scenes ``use``, bulk bins, T and shear rate joined by z."""
    if var not in sweep:
        return not_made("eq9", f"no {var} in the sweep dataset (made before granflow had it: "
                        "re-reduce the scenes)", temperature=tname)
    d = float(sweep.attrs["d"])
    tscale, sscale = temperature_scale(d), shear_rate_scale(d)
    try:
        Ts, Ss = [], []
        for i in use:
            _, T, s = bulk_pairs(sweep, i, var)
            Ts.append(T / tscale)
            Ss.append(s / sscale)
        f9 = fits.fit_shear_rate_temperature(np.concatenate(Ts) if Ts else [],
                                             np.concatenate(Ss) if Ss else [])
    except BinMismatchError as err:
        f9 = not_made("eq9", str(err))
    return with_exclusions(f9, "eq9", info, temperature=tname,
                           z_window=[EQ10_BED_MARGIN_D, f"h - {EQ10_SURFACE_MARGIN_D:g}"])


def _power_law_fits(sweep: xr.Dataset, th: float, use: Sequence[str],
                    per: dict[str, dict[str, FitResult]], f9s: dict[str, FitResult],
                    info: dict[str, Any]) -> list[Pair]:
    """Fig. 10: ξ/d (Eq. 7, with and without slip) and δ/(βd) against Γ."""
    cond = Condition(theta=th)
    ok = [i for i in use if i in per]
    n_of = {i: int(sweep["n_paper"].sel(scene=i)) for i in ok}
    ns = set(n_of.values())
    kept = [i for i in ok if n_of[i] not in paper.XI_EXCLUDED_N] \
        if ns - set(paper.XI_EXCLUDED_N) else ok
    left = sorted({n_of[i] for i in ok if i not in kept})
    pairs = []
    for key, k7, pname, c_xi in (("xi_power", "eq7", "xi_over_d", cond),
                                 ("xi_power_slip", "eq7_slip", "xi_slip_over_d",
                                  cond.with_items(eq7="slip"))):
        conv = [i for i in kept if per[i][k7].converged]
        fxi = fits.fit_xi_power_law(values_at(sweep, "gamma", conv),
                                    [per[i][k7].value(pname) for i in conv],
                                    [per[i][k7].std(pname) for i in conv])
        if key == "xi_power_slip":
            fxi = renamed(fxi, key)
        pairs.append((c_xi, with_exclusions(fxi, key, info, n_paper_left_out=left,
                                            n_eq7_failed=len(kept) - len(conv))))
    for tname, f9 in f9s.items():
        cond_d = cond.with_items(quantity="delta_over_beta_d", T=tname)
        if not f9.converged:
            fdl = not_made("delta_power", f"β unavailable: the Eq. 9 fit failed ({f9.message})")
        else:
            beta = f9.value("beta")
            conv12 = [i for i in kept if per[i]["eq12"].converged]
            dl = [per[i]["eq12"].value("delta_over_d") / beta for i in conv12]
            dle = [per[i]["eq12"].std("delta_over_d") / beta for i in conv12]
            fdl = renamed(fits.fit_xi_power_law(values_at(sweep, "gamma", conv12), dl, dle),
                          "delta_power")
            fdl = with_exclusions(fdl, "delta_power", info, beta=beta, n_paper_left_out=left)
        pairs.append((cond_d, tag_fit(fdl, "delta_power", temperature=tname)))
    return pairs


def _vibration_not_applicable(message: str, theta: float | None = None) -> list[Pair]:
    """The laws over the vibrated scenes of one angle (Fig. 8d, Eq. 9, Fig. 10) when the
    grid cannot feed them: one not-applicable fit each, at ``theta`` (default the paper's
    20°)."""
    th = paper.VIBRATION_THETA if theta is None else theta
    out = [(Condition(theta=th), not_made("phi_bulk", message))]
    out += [(Condition(theta=th, T=t), not_made("eq9", message, temperature=t))
            for t, _ in TEMPERATURES]
    out += [(Condition(theta=th), not_made("xi_power", message)),
            (Condition(theta=th, eq7="slip"), not_made("xi_power_slip", message))]
    out += [(Condition(theta=th, quantity="delta_over_beta_d", T=t),
             not_made("delta_power", message, temperature=t)) for t, _ in TEMPERATURES]
    return out


def vibration_fits(sweep: xr.Dataset, include_unsteady: bool = False) -> list[Pair]:
    """The vibration-driven regime, per θ: Fig. 8d, Eqs. 7, 10, 12 per scene, Eq. 9 and
    Fig. 10."""
    vib_all = scenes_of(sweep, regime="vibration", vibrated=True)
    thetas = sorted({float(sweep["theta"].sel(scene=i)) for i in vib_all})
    if not thetas:
        return _vibration_not_applicable(
            f"{NA}no vibrated scene (Γ > 0) of the vibration-driven regime in the study's "
            f"grid, at θ = {paper.VIBRATION_THETA:g}° or any other angle")
    pairs: list[Pair] = []
    for th in thetas:
        group = [i for i in vib_all if math.isclose(float(sweep["theta"].sel(scene=i)), th)]
        use, info = split_steady(sweep, group, include_unsteady)
        short = grid_too_small("phi_bulk", len(group), f"vibrated scene(s) at θ = {th:g}°")
        pairs.append((Condition(theta=th), with_exclusions(
            not_made("phi_bulk", short) if short else _bulk_phi_fit(sweep, use), "phi_bulk",
            info)))
        per: dict[str, dict[str, FitResult]] = {}
        for i in group:
            out, fitted = _vibrated_scene_fits(sweep, i, include_unsteady)
            pairs += out
            if fitted is not None:
                per[i] = fitted
        f9s = {}
        for tname, var in TEMPERATURES:
            f9s[tname] = _eq9_fit(sweep, use, var, tname, info)
            pairs.append((Condition(theta=th, T=tname), f9s[tname]))
        short = _power_law_short(sweep, group, th)
        if short:
            pairs += [p for p in _vibration_not_applicable(short, th)
                      if p[1].extra["key"] in ("xi_power", "xi_power_slip", "delta_power")]
        else:
            pairs += _power_law_fits(sweep, th, use, per, f9s, info)
    return pairs


def _power_law_short(sweep: xr.Dataset, group: Sequence[str], th: float) -> str:
    """The not-applicable message of Fig. 10's power laws at θ when the grid's vibrated
    scenes there (the paper's left-out N excepted when other N exist) span fewer than 2 Γ
    or number fewer than the law's parameters + 1; else ""."""
    n_of = {i: int(sweep["n_paper"].sel(scene=i)) for i in group}
    kept = [i for i in group if n_of[i] not in paper.XI_EXCLUDED_N] \
        if set(n_of.values()) - set(paper.XI_EXCLUDED_N) else list(group)
    gammas = {round(float(sweep["gamma"].sel(scene=i)), 9) for i in kept}
    need = applicable.need("xi_power")
    if len(gammas) >= 2 and len(kept) >= need:
        return ""
    return (f"{NA}{len(gammas)} Γ value(s) and {len(kept)} vibrated scene(s) at θ = {th:g}° "
            f"in the grid; Fig. 10's power law needs at least 2 Γ and {need} scenes")


class BinMismatchError(ValueError):
    """T and the shear rate of a scene do not share their bins (names the scene and z)."""


def bulk_pairs(sweep: xr.Dataset, i: str, temperature: str = "T"
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(z/d, T, γ̇) of the scene named i on its bulk bins, joined by z (Eq. 9's points).

    The bulk is 1 d <= z <= h − 2 d (as Eq. 10). Every bin there must carry both a finite T
    and a finite γ̇; a bin with only one of them raises :class:`BinMismatchError` naming
    the scene and the heights, never dropped silently.
    """
    z = sweep["z_over_d"].values.astype(float)
    h = float(sweep["h_over_d"].sel(scene=i))
    T = sweep[temperature].sel(scene=i).values.astype(float)
    s = sweep["shear_rate"].sel(scene=i).values.astype(float)
    band = (z >= EQ10_BED_MARGIN_D) & (z <= h - EQ10_SURFACE_MARGIN_D)
    ft, fs = np.isfinite(T) & band, np.isfinite(s) & band
    if np.any(ft != fs):
        bad = z[ft != fs]
        raise BinMismatchError(
            f"scene {i}: {temperature} and shear_rate do not line up "
            f"in the bulk ({EQ10_BED_MARGIN_D:g} <= z/d <= h/d - {EQ10_SURFACE_MARGIN_D:g}): "
            f"only one of them at z/d = {', '.join(f'{v:.3g}' for v in bad[:6])}")
    keep = ft & fs
    return z[keep], T[keep], s[keep]
