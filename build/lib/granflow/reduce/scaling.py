"""Dimensionless views of granflow's SI fields: the one place where the paper's scalings live.

Lengths by d, velocities by sqrt(g d), temperature by g d, stresses by rho g d, shear rate by
sqrt(g/d), time by sqrt(d/g) -- the scalings of Figs. 4-13 and Eqs. 7, 9, 10, 12 of the paper.
Inside the pipeline everything stays SI; only plots and fits call these functions.
"""

from __future__ import annotations

import math

import xarray as xr

from granflow.model.scene import G

__all__ = ["z_over_d", "velocity_scale", "temperature_scale", "stress_scale",
           "shear_rate_scale", "time_scale", "dimensionless", "SCALES"]

#: variable name -> (which scale divides it, long_name suffix)
SCALES = {
    "vx": "velocity", "vy": "velocity", "vz": "velocity", "vy_phase": "velocity",
    "vy_amplitude": "velocity", "mean_vx": "velocity", "surface_vx": "velocity",
    "vx_slab": "velocity",
    "T": "temperature",
    "sigma_xx": "stress", "sigma_yy": "stress", "sigma_zz": "stress", "sigma_xz": "stress",
    "kinetic_stress": "stress", "contact_stress": "stress",
    "shear_rate": "shear_rate",
    "free_surface": "length",
    "phi": "none", "vy_lag": "none",
}
_SYMBOL = {"velocity": "sqrt(g d)", "temperature": "g d", "stress": "rho g d",
           "shear_rate": "sqrt(g / d)", "length": "d", "none": "1", "time": "sqrt(d / g)"}


def z_over_d(z, d: float):
    """Height in bead diameters, z/d."""
    return z / d


def velocity_scale(d: float, g: float = G) -> float:
    """sqrt(g d) (m/s), the velocity unit of Eqs. 5-7 and 12."""
    return math.sqrt(g * d)


def temperature_scale(d: float, g: float = G) -> float:
    """g d (m^2/s^2), the temperature unit of Eqs. 9-10."""
    return g * d


def stress_scale(d: float, density: float, g: float = G) -> float:
    """rho g d (Pa), the stress unit."""
    return density * g * d


def shear_rate_scale(d: float, g: float = G) -> float:
    """sqrt(g/d) (1/s): shear_rate * sqrt(d/g) is the rescaled shear rate of Eq. 9."""
    return math.sqrt(g / d)


def time_scale(d: float, g: float = G) -> float:
    """sqrt(d/g) (s)."""
    return math.sqrt(d / g)


def dimensionless(ds: xr.Dataset, *, d: float | None = None, density: float | None = None,
                  g: float = G) -> xr.Dataset:
    """Dimensionless copy of a profiles Dataset (from :func:`granflow.reduce.profiles.depth_profiles`).

    Parameters
    ----------
    ds : xarray.Dataset
        SI fields with ``attrs["units"]`` on every variable.
    d : float, optional
        Bead diameter (m); default ``ds.attrs["d"]``.
    density : float, optional
        Bead density (kg/m^3), for the stresses; default ``ds.attrs["density"]``.
    g : float, default granflow.model.scene.G
        Gravitational acceleration (m/s^2).

    Returns
    -------
    xarray.Dataset
        Variables of :data:`SCALES` divided by their scale (z/d, v/sqrt(g d), T/(g d),
        sigma/(rho g d), shear_rate sqrt(d/g), free_surface/d), with ``units = "1"``,
        ``attrs["scale"]`` naming the divisor and ``attrs["scale_value"]`` its SI value. The
        dimension ``z`` is replaced by ``z_over_d`` and ``time`` by ``t/sqrt(d/g)`` kept in
        the coordinate ``time_over_tau``. Variables without a known scale are dropped.
    """
    d = float(d if d is not None else ds.attrs["d"])
    rho = density if density is not None else ds.attrs.get("density")
    values = {"velocity": velocity_scale(d, g), "temperature": temperature_scale(d, g),
              "shear_rate": shear_rate_scale(d, g), "length": d, "none": 1.0}
    if rho is not None:
        values["stress"] = stress_scale(d, float(rho), g)
    out = xr.Dataset(attrs={**ds.attrs, "g": g, "d": d, "dimensionless": 1})
    for name, var in ds.data_vars.items():
        kind = SCALES.get(name)
        if kind is None or kind not in values:
            continue
        scaled = var / values[kind]
        scaled.attrs = {**var.attrs, "units": "1", "scale": _SYMBOL[kind],
                        "scale_value": values[kind],
                        "long_name": f"{var.attrs.get('long_name', name)} / {_SYMBOL[kind]}"
                        if kind != "none" else var.attrs.get("long_name", name)}
        out[name] = scaled
    if "z" in out.dims:
        zd = (ds["z"] / d).values
        out = out.drop_vars([c for c in ("z_over_d",) if c in out.coords])
        out = out.assign_coords(z=("z", zd)).rename(z="z_over_d")
        out["z_over_d"].attrs = {"units": "1", "long_name": "height above the bed top / d",
                                 "scale": "d", "scale_value": d}
    if "time" in out.dims:
        tau = time_scale(d, g)
        out = out.assign_coords(time_over_tau=("time", (ds["time"] / tau).values,
                                               {"units": "1", "scale": _SYMBOL["time"],
                                                "scale_value": tau,
                                                "long_name": "time / sqrt(d / g)"}))
    return out
