"""The sweep dataset as the fits read it: its scenes by regime (each selected by its name),
their numbers, profiles and conditions, and which of them are steady."""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np
import xarray as xr

from granflow.core.paper_values import Condition


def scene_condition(theta: float, n_paper: int | None = None, gamma: float | None = None,
                    lambda_over_d: float | None = None, unsteady: bool = False) -> Condition:
    """``"theta=20, N=62500, gamma=2.13, lambda_over_d=3"`` (N is Table 2's N), carrying the
    numbers."""
    return Condition(theta=float(theta), N=None if n_paper is None else int(n_paper),
                     gamma=None if gamma is None else float(gamma),
                     lambda_over_d=None if lambda_over_d is None else float(lambda_over_d),
                     unsteady=bool(unsteady))


def scenes_of(sweep: xr.Dataset, regime: str | None = None, vibrated: bool | None = None,
              lambda_over_d: float | None = None) -> list[str]:
    """The names of the scenes of a regime (vibrated or not, at a λ/d), in the sweep's
    order; every scene is then selected by its name (``sel(scene=name)``)."""
    idx = []
    for name in sweep["scene"].values.astype(str) if "scene" in sweep.dims else []:
        s = sweep.sel(scene=name)
        if regime is not None and str(s["regime"].values) != regime:
            continue
        if vibrated is not None and (float(s["gamma"]) > 0) != vibrated:
            continue
        if lambda_over_d is not None and not math.isclose(float(s["lambda_over_d"]),
                                                          lambda_over_d):
            continue
        idx.append(str(name))
    return idx


def values_at(ds: xr.Dataset, var: str, names: Sequence[str]) -> np.ndarray:
    """``var`` of the scenes ``names`` (by name), as numbers."""
    return ds[var].sel(scene=list(names)).values.astype(float)


def scene_meta(sweep: xr.Dataset, i: str) -> dict[str, Any]:
    s = sweep.sel(scene=i)
    return {"scene": str(s["scene"].values), "theta": float(s["theta"]),
            "n_paper": int(s["n_paper"]), "gamma": float(s["gamma"]),
            "lambda_over_d": float(s["lambda_over_d"]), "steady": bool(int(s["steady"])),
            "steady_reason": str(s["steady_reason"].values) if "steady_reason" in s else "",
            "h_over_d": float(s["h_over_d"]),
            "n_sim": int(s["n_beads"] if "n_beads" in s else s["N"]),
            "duplicate": duplicated(sweep, i)}


def duplicated(sweep: xr.Dataset, i: str) -> bool:
    """Another scene has the same (theta, Table 2 N, Gamma, lambda/d) as scene i."""
    cols = ("theta", "n_paper", "gamma", "lambda_over_d")
    keys = np.round(np.stack([sweep[c].values.astype(float) for c in cols], axis=-1), 9)
    mine = np.round([float(sweep[c].sel(scene=i)) for c in cols], 9)
    return int(np.sum(np.all(keys == mine, axis=-1))) > 1


def condition_of(m: dict[str, Any]) -> Condition:
    """Scene condition; the simulated N is added when another scene shares the Table 2 N."""
    cond = scene_condition(m["theta"], m["n_paper"], m["gamma"], m["lambda_over_d"],
                           unsteady=not m["steady"])
    return cond.with_items(n_sim=int(m["n_sim"])) if m["duplicate"] else cond


def split_steady(sweep: xr.Dataset, idx: Sequence[str], include_unsteady: bool
                 ) -> tuple[list[str], dict[str, Any]]:
    """Scenes entering a multi-scene fit, and the extras that say which were left out."""
    unsteady = [i for i in idx if not bool(int(sweep["steady"].sel(scene=i)))]
    names = list(unsteady)
    if include_unsteady:
        return list(idx), {"n_unsteady_included": len(unsteady), "unsteady_included": names}
    return ([i for i in idx if i not in unsteady],
            {"n_excluded_unsteady": len(unsteady), "excluded_unsteady": names})


def profile_of(sweep: xr.Dataset, i: str, var: str, zmin: float = 0.0,
               zmax: float | None = None, strict_min: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(z/d, values) of scene i between zmin < z/d <= zmax (zmax default h/d)."""
    z = sweep["z_over_d"].values.astype(float)
    y = sweep[var].sel(scene=i).values.astype(float)
    h = float(sweep["h_over_d"].sel(scene=i))
    top = h if zmax is None else zmax
    keep = (z > zmin if strict_min else z >= zmin) & (z <= top) & np.isfinite(y)
    return z[keep], y[keep]
