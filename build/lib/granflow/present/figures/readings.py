"""The vibration profile figure: both readings of the base side by side, with the beds' spread.

Rows Γ = 2.13 and 6.40; columns v_x(z), T(z) (total, solid, and incoherent, dashed) and the
v_y envelope sqrt(2 ⟨v_y²⟩_phase) of Eq. 12, all against z/d above the bed top. Each line is
the mean over beds, the band their min-max. The paper's one number on these axes, Eq. 12 at
Γ = 2.13 (v_y/√(gd) = 0.115 exp(−0.112 z/d), Fig. 13b), is the grey dotted line.
"""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from granflow.analysis import vy_envelope as envelope
from granflow.analysis import vibration_readings as vr
from granflow.core.paper_values import lookup
from granflow.present.figures.style import _figure, _nodata, save_figure

__all__ = ["GAMMAS", "readings_figure"]

GAMMAS = (2.13, 6.40)
_COLOURS = {"moving": "C0", "still": "C3"}


def _stack(profiles: xr.Dataset, reading: str, gamma: float, var: str) -> np.ndarray:
    """(seed, z) of ``var`` (the v_y envelope for ``"vy_env"``) at one reading and Γ."""
    mask = (profiles["reading"].values.astype(str) == reading) & np.isclose(
        profiles["gamma"].values.astype(float), gamma)
    idx = np.flatnonzero(mask)
    if var == "vy_env":
        return np.array([envelope.vy_envelope(profiles["vy_phase"].values[k].astype(float))
                         for k in idx]).reshape(idx.size, -1)
    return profiles[var].values[idx].astype(float)


def _band(ax, z: np.ndarray, ys: np.ndarray, colour: str, style: str, label: str) -> None:
    if ys.size == 0 or not np.isfinite(ys).any():
        return
    with warnings.catch_warnings():  # all-NaN bins above the pile
        warnings.simplefilter("ignore", RuntimeWarning)
        mean, lo, hi = np.nanmean(ys, 0), np.nanmin(ys, 0), np.nanmax(ys, 0)
    ok = np.isfinite(mean)
    ax.plot(mean[ok], z[ok], style, color=colour, label=label)
    ax.fill_betweenx(z[ok], lo[ok], hi[ok], color=colour, alpha=0.2, lw=0)


def readings_figure(profiles: xr.Dataset, outdir: str | os.PathLike,
                    name: str = "vibration-profiles") -> Path:
    """Draw the figure from the reduced profiles of both readings; returns the PNG path."""
    fig, axes = _figure(len(GAMMAS), 3, height=2.2 * len(GAMMAS), sharey="row")
    fig.set_size_inches(7.0, 2.4 * len(GAMMAS))
    fig.subplots_adjust(hspace=0.4)
    z = profiles["z_over_d"].values.astype(float)
    pv = lookup("gamma_vy", "theta=20, N=62500, gamma=2.13")
    kv = lookup("kappa", "theta=20, N=62500, gamma=2.13")
    for row, gamma in enumerate(GAMMAS):
        ax_v, ax_t, ax_y = axes[row]
        drawn = False
        for reading in vr.READINGS:
            c = _COLOURS[reading]
            vx = _stack(profiles, reading, gamma, "vx")
            drawn |= vx.size > 0
            _band(ax_v, z, vx, c, "-", f"floor {reading}")
            _band(ax_t, z, _stack(profiles, reading, gamma, "T"), c, "-", f"{reading}, total")
            _band(ax_t, z, _stack(profiles, reading, gamma, "T_incoherent"), c, "--",
                  f"{reading}, incoherent")
            _band(ax_y, z, _stack(profiles, reading, gamma, "vy_env"), c, "-",
                  f"floor {reading}")
        if not drawn:
            for ax in axes[row]:
                _nodata(ax)
            continue
        if math.isclose(gamma, 2.13) and pv is not None and kv is not None:
            zz = np.linspace(0, float(np.nanmax(profiles["h_over_d"].values)), 50)
            ax_y.plot(pv.value * np.exp(-kv.value * zz), zz, ":", color="0.4",
                      label="paper, Eq. 12")
        ax_t.set_xscale("log")
        ax_v.set_ylabel(f"z/d   (Γ = {gamma:g})")
        ax_v.set_xlabel("v_x/√(gd)")
        ax_t.set_xlabel("T/(gd)")
        ax_y.set_xlabel("v_y envelope /√(gd)")
        for ax in axes[row]:
            ax.legend(loc="upper right", fontsize=4.5)
    return save_figure(fig, outdir, name, formats=("png",))[0]
