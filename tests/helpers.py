"""What several test files share: the repository root, a tiny scene, a resolved config, a
stand-in for LIGGGHTS, synthetic datasets that follow the paper's laws, and a spy on the
figures' texts.

The synthetic builders (profiles datasets following README's contract, built from the
paper's laws, a sweep of them and an h_stop dataset) type the laws in from the paper
(Gaudel & Kiesgen de Richter 2019), not from granflow.analysis, so a wrong law in the
package does not make its own test data.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import matplotlib.text
import numpy as np
import xarray as xr

from granflow.model import config as gconfig
from granflow.model.material import Material
from granflow.model.scene import Bed, Box, G, Scene, Timing, Vibration
from granflow.present.figures import style
from granflow.reduce import collect

ROOT = Path(__file__).resolve().parents[1]


def fake_liggghts(input_file, cwd, log_file=None, **_kwargs):
    """Stands in for LIGGGHTS: writes the files an input asks for, empty."""
    cwd = Path(cwd)
    text = (cwd / input_file).read_text()
    for m in re.finditer(r"^(?:write_restart\s+(\S+)|dump\s+\S+\s+\S+\s+\S+\s+\d+\s+(\S+))",
                         text, re.MULTILINE):
        (cwd / (m.group(1) or m.group(2))).write_text("")
    Path(log_file).write_text("fake\n")
    return ""


def resolve_config(cfg: dict) -> dict:
    """A user config resolved against the shipped presets (validated, defaults filled in)."""
    return gconfig.resolve(cfg, ROOT / "config" / "presets")


def tiny_scene(**overrides) -> Scene:
    """A scene of a few hundred beads that LIGGGHTS runs in seconds."""
    kwargs = dict(material=Material(), box=Box(8, 8), bed=Bed(), theta_deg=24.0,
                  n_particles=300, vibration=Vibration(gamma=0.0),
                  timing=Timing(dt=1e-4, settle_time=0.2, tilt_time=0.1, segment_time=0.098,
                                max_time=0.4, average_time=0.196))
    kwargs.update(overrides)
    return Scene(**kwargs)


D = 0.006
RHO = 2500.0
BOX = (8, 8)
PAPER_NV = (20.92, 33.56, 4.73)     # Eq. 1 at Gamma = 0
PAPER_V21 = (20.47, 32.0, 2.19)     # Eq. 1 at Gamma = 0.21
C3D, PHI_MAX = 0.009, 0.595
C_SURFACE = 0.18
ALPHA, BETA = 1.33, 2.0 / 3.0
XI_A = 28.5                          # xi/d = XI_A / Gamma
GAMMA_VY = 0.115
GAMMA_C, THETA_GC = 0.28, 22.0
INCOHERENT_FRACTION = 0.8
H_OVER_D = {5000: 2.0, 12500: 5.0, 37500: 15.0, 62500: 25.0, 87500: 35.0, 112500: 45.0}


def eq1_h_stop(theta_deg, theta1_deg: float, theta2_deg: float, L: float):
    """Eq. 1, tan θ = tan θ1 + (tan θ2 − tan θ1) exp(−h_stop/(L d)), solved for h_stop/d:
    L ln[(tan θ2 − tan θ1)/(tan θ − tan θ1)]."""
    t = np.tan(np.radians(np.asarray(theta_deg, float)))
    t1, t2 = np.tan(np.radians(theta1_deg)), np.tan(np.radians(theta2_deg))
    return L * np.log((t2 - t1) / (t - t1))


def eq7_velocity(z_over_d, vs_over_sqrt_gd: float, xi_over_d: float, h_over_d: float):
    """Eq. 7 (exponential profile of the vibrated pile, in sqrt(g d)):
    v(z) = v_s (1 − exp(−z/ξ)) / (1 − exp(−h/ξ)), so v(h) = v_s."""
    z = np.asarray(z_over_d, float)
    return vs_over_sqrt_gd * (1 - np.exp(-z / xi_over_d)) / (1 - np.exp(-h_over_d / xi_over_d))


def n_sim(n_paper: int) -> int:
    return int(round(n_paper * BOX[0] * BOX[1] / 2000))


def synthetic_profiles(theta: float, n_paper: int, gamma: float, lambda_over_d: float = 3.0,
                       *, kind: str = "bagnold", steady: bool = True, noise: float = 0.003,
                       seed: int = 0, bin_width_over_d: float = 0.5) -> xr.Dataset:
    """A profiles.nc-like Dataset whose fields follow the paper's laws.

    kind "bagnold": Eq. 4 velocity with v_s from Eq. 6 (c = 0.18, h_stop_eff from the paper's
    Gamma = 0 flow rule), phi_bulk from Eq. 2. kind "exponential": Eq. 7 with xi/d = 28.5/Gamma,
    T from Eq. 9 (alpha = 1.33, beta = 2/3), vy_phase with the envelope of Eq. 12
    (kappa = 1/(beta xi)).
    """
    rng = np.random.default_rng(seed)
    h = H_OVER_D[n_paper]
    w = bin_width_over_d
    zd = np.arange(-2.0 + w / 2, h + 3.0, w)
    z = zd * D
    sq = math.sqrt(G * D)
    inside = (zd > 0) & (zd <= h)
    if kind == "bagnold":
        hnv = float(eq1_h_stop(theta, *PAPER_NV))
        heff = hnv / lambda_over_d
        # Eq. 6: v_s / sqrt(g h) = c (h / h_stop_eff − 1)
        vs = C_SURFACE * (h / heff - 1.0) * math.sqrt(G * h * D)
        u = np.clip(zd, 0, h)
        # Eq. 4 (Bagnold): v(z) = v_s [h^{3/2} − (h − z)^{3/2}] / h^{3/2}, and its dv/dz
        v = vs * (h**1.5 - (h - u) ** 1.5) / h**1.5
        shear = vs * 1.5 * np.sqrt(np.clip(h - u, 0, None)) / h**1.5 / D
        # Eq. 2: phi = phi_max − c3D (theta − theta1)
        phib = PHI_MAX - C3D * (theta - PAPER_NV[0])
        T = np.full(zd.shape, 0.01 * G * D)
        xi = math.nan
    else:
        xi = XI_A / gamma                       # Fig. 10: xi/d ∝ 1/Gamma
        vs = 0.02 * gamma * sq
        u = np.clip(zd, 0, h)
        v = eq7_velocity(u, vs / sq, xi, h) * sq
        # dv/dz of Eq. 7 in sqrt(gd)/d: v_s exp(−z/ξ) / (ξ (1 − exp(−h/ξ)))
        gd = (vs / sq) * np.exp(-u / xi) / (xi * (1 - np.exp(-h / xi)))
        shear = gd * math.sqrt(G / D)
        # Eq. 9: dv/dz / sqrt(g/d) = alpha (T / (g d))^beta, solved for T
        T = (gd / ALPHA) ** (1.0 / BETA) * G * D
        phib = 0.59
    v = np.where(zd > 0, v, 0.0) * (1 + noise * rng.standard_normal(zd.size))
    shear = shear * (1 + noise * rng.standard_normal(zd.size))
    T = T * (1 + noise * rng.standard_normal(zd.size))
    phi = np.where(inside, phib, 0.0)
    phi = np.where((zd > h - 1.0) & inside, 0.5 * phib, phi)
    phi = np.where(zd <= 0, 0.3, phi) * (1 + noise * rng.standard_normal(zd.size))
    sig_zz = RHO * G * math.cos(math.radians(theta)) * np.clip(h - zd, 0, None) * D * phib
    phases = np.arange(4) * math.pi / 2
    # Eq. 12: the v_y envelope gamma_vy exp(−kappa z) sqrt(g d), kappa = 1/(beta xi)
    kappa = 1.0 / (BETA * xi) if math.isfinite(xi) else 0.5
    env = GAMMA_VY * np.exp(-kappa * np.clip(zd, 0, None)) * sq * (gamma > 0)
    vyp = env[None, :] * np.cos(phases)[:, None] * (1 + noise * rng.standard_normal(
        (4, zd.size)))
    dt = 1e-4
    steps = np.arange(0, 4000, 50)
    t = steps * dt
    fs = h * D * (1 + 0.001 * rng.standard_normal(t.size))
    ds = xr.Dataset(
        {
            "phi": ("z", phi, {"units": "1", "long_name": "solid volume fraction"}),
            "density": ("z", RHO * phi, {"units": "kg m-3", "long_name": "bulk density"}),
            "vx": ("z", v, {"units": "m s-1", "long_name": "v_x"}),
            "vy": ("z", np.zeros(zd.size), {"units": "m s-1", "long_name": "v_y"}),
            "vz": ("z", np.zeros(zd.size), {"units": "m s-1", "long_name": "v_z"}),
            "T": ("z", np.where(inside, T, np.nan), {"units": "m2 s-2", "long_name": "T"}),
            # the incoherent part: a fixed fraction INCOHERENT_FRACTION of the total
            "T_incoherent": ("z", np.where(inside, INCOHERENT_FRACTION * T, np.nan),
                             {"units": "m2 s-2", "long_name": "T about the phase mean"}),
            "sigma_xx": ("z", sig_zz, {"units": "Pa", "long_name": "sigma_xx"}),
            "sigma_yy": ("z", sig_zz, {"units": "Pa", "long_name": "sigma_yy"}),
            "sigma_zz": ("z", sig_zz, {"units": "Pa", "long_name": "sigma_zz"}),
            "sigma_xz": ("z", sig_zz * math.tan(math.radians(theta)),
                         {"units": "Pa", "long_name": "sigma_xz"}),
            "shear_rate": ("z", np.where(inside, shear, np.nan),
                           {"units": "s-1", "long_name": "shear rate"}),
            "vy_phase": (("phase", "z"), vyp, {"units": "m s-1", "long_name": "v_y(phase)"}),
            "vy_amplitude": ("z", env, {"units": "m s-1", "long_name": "amplitude"}),
            "vy_lag": ("z", np.zeros(zd.size), {"units": "rad", "long_name": "lag"}),
            "mean_vx": ("time", np.full(t.size, float(np.mean(v[inside]))),
                        {"units": "m s-1", "long_name": "mean vx"}),
            "surface_vx": ("time", np.full(t.size, vs) * (1 + noise * rng.standard_normal(
                t.size)), {"units": "m s-1", "long_name": "surface vx"}),
            "free_surface": ("time", fs, {"units": "m", "long_name": "free surface"}),
        },
        coords={"z": ("z", z, {"units": "m"}), "z_over_d": ("z", zd, {"units": "1"}),
                "phase": ("phase", phases, {"units": "rad"}),
                "time": ("time", t, {"units": "s"}), "timestep": ("time", steps)},
    )
    dl = f"{1 / lambda_over_d:.3f}"
    name = f"theta~{theta:g}/N~{n_paper}/gamma~{gamma:g}/dl~{dl}"
    ds.attrs.update(d=D, density=RHO, dt=dt, first_timestep=2000, last_timestep=3950,
                    bin_width=w * D, steady=int(steady),
                    steady_reason="steady" if steady else "not steady at the time limit",
                    simulated_time_s=0.4, seed=1, liggghts_version="synthetic",
                    granflow_version="test", scene_name=name, theta_deg=theta, gamma=gamma,
                    n_particles=n_sim(n_paper), lambda_over_d=lambda_over_d,
                    scene=json.dumps({"box": {"lx_over_d": BOX[0], "ly_over_d": BOX[1]}}))
    return ds


GRAVITY = [(21.0, 112500, 0.0), (22.0, 37500, 0.0), (22.0, 112500, 0.13), (24.0, 12500, 0.0),
           (24.0, 37500, 0.021), (24.0, 112500, 0.21), (28.0, 12500, 0.0),
           (28.0, 37500, 0.043), (28.0, 112500, 0.21)]
VIBRATION = [(20.0, n, g) for n in (37500, 62500, 112500) for g in (2.13, 4.26, 6.40)]


def synthetic_sweep(unsteady: tuple[int, ...] = ()) -> xr.Dataset:
    """A sweep of 9 gravity and 9 vibrated scenes (the indices in ``unsteady`` not steady)."""
    dss, points = [], {}
    for k, (th, n, g) in enumerate(GRAVITY + VIBRATION):
        vib = th == 20.0
        ds = synthetic_profiles(th, n, g, kind="exponential" if vib else "bagnold",
                                steady=k not in unsteady, seed=k)
        dss.append(ds)
        points[ds.attrs["scene_name"]] = {"regime": "vibration" if vib else "gravity",
                                          "row": "v20" if vib else "g", "n_paper": n}
    return collect.collect(dss, points=points)


#: synthetic_hstop's N-based heights lie this far (d) above its measured ones
NOMINAL_OFFSET = 0.8


def synthetic_hstop(seed: int = 0) -> xr.Dataset:
    """h_stop cases: Eq. 1 at Gamma = 0 and 0.21, and h_stop(Gamma) at 22 deg (Gamma_c = 0.28)."""
    rng = np.random.default_rng(seed)
    rows = []
    for th in (21.5, 22.0, 23.0, 24.0, 26.0, 28.0, 30.0):
        rows.append((th, 0.0, float(eq1_h_stop(th, *PAPER_NV)), "value"))
    for th in (21.0, 23.0, 24.0, 26.0, 28.0, 30.0):
        rows.append((th, 0.21, float(eq1_h_stop(th, *PAPER_V21)), "value"))
    h0 = float(eq1_h_stop(THETA_GC, *PAPER_NV))
    # Fig. 6: h_stop falls linearly with Gamma, h_stop(Gamma) = h_stop(0) (1 − Gamma/Gamma_c)
    for g in (0.021, 0.043, 0.13):
        rows.append((THETA_GC, g, h0 * (1 - g / GAMMA_C), "value"))
    rows.append((THETA_GC, 0.21, 60.0, "lower_bound"))
    rows.append((32.0, 0.0, 1.0, "upper_bound"))
    th, g, h, kind = (np.array(c) for c in zip(*rows))
    h = h * (1 + 0.002 * rng.standard_normal(h.size))
    return xr.Dataset(
        {"h_stop": ("case", h * D, {"units": "m"}),
         "h_stop_over_d": ("case", h, {"units": "1"}),
         "half_width_over_d": ("case", np.full(h.size, 0.25), {"units": "1"}),
         # the N-based height: the beads in the bed's gaps lie NOMINAL_OFFSET above
         "h_stop_nominal_over_d": ("case", h + NOMINAL_OFFSET, {"units": "1"}),
         "half_width_nominal_over_d": ("case", np.full(h.size, 0.25), {"units": "1"}),
         "kind": ("case", kind.astype(str)),
         "n_probes": ("case", np.full(h.size, 5)),
         "simulated_time": ("case", np.full(h.size, 3.0), {"units": "s"})},
        coords={"theta": ("case", th.astype(float), {"units": "degree"}),
                "gamma": ("case", g.astype(float)),
                "lambda_over_d": ("case", np.full(h.size, 3.0))},
        attrs={"granflow_version": "test"})


def texts_of(monkeypatch) -> dict[str, list[str]]:
    """Capture every text drawn on each figure before it is saved (at a test resolution)."""
    monkeypatch.setitem(style.RC, "savefig.dpi", 60)
    seen: dict[str, list[str]] = {}
    real = style.save_figure

    def spy(fig, outdir, name, formats=("png", "pdf"), **kw):
        seen[name] = [t.get_text() for t in fig.findobj(matplotlib.text.Text)]
        return real(fig, outdir, name, formats, **kw)

    monkeypatch.setattr(style, "save_figure", spy)
    return seen


def dry_run_jobs(text: str) -> list[dict[str, str]]:
    """The jobs of a Snakemake dry run's listing: rule name and its fields (input, output,
    log, benchmark, ...)."""
    jobs: list[dict[str, str]] = []
    for line in text.splitlines():
        if m := re.match(r"^(?:local)?(?:rule|checkpoint) (\w+):$", line):
            jobs.append({"rule": m.group(1)})
        elif jobs and (m := re.match(r"^    (\w+): (.*)$", line)):
            jobs[-1][m.group(1)] = m.group(2)
    return jobs
