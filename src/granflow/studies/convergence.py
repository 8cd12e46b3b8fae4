"""Convergence study: one numerical knob at a time, the observables' error against the cost.

Knobs and what each variant runs (all from the config's ``convergence`` section, on a small
base and with a fixed protocol, so that every variant of a knob is comparable; the runs are
not the steady states of the sweep):

* ``dt`` and ``base`` for a gravity-driven scene and a vibration-driven scene: one
  ``granflow.run.simulate`` run each (settle, tilt, ``transient_time`` of flow, then
  ``average_time`` averaged; :class:`granflow.run.simulate.FixedController`), reduced by
  :func:`granflow.run.reduction.reduce_run`. The ``dt`` runs share the default base, the ``base``
  runs the default dt.
* ``average_time`` and ``bin_width`` reuse the default run's dumps: the last k averaging
  segments, or other bin widths. Their cost is the default run's, scaled by its simulated
  time (windows) or equal to it (bins): no new simulation.
* ``short_dt``: from the default gravity run's last restart, ``short_time`` of flow at each
  dt, down to the paper's ~1e-6 s (a full run at 1e-6 s is unaffordable on 2 cores).
* ``hstop_dt``: one h_stop bisection (:func:`granflow.run.hstop.hstop_step` in a loop) per dt.
* ``restitution``: :func:`granflow.engine.collision.measure_restitution` at each dt (bead/bead).

Observables: v_s and xi of Eq. 7 (:func:`granflow.analysis.fits.fit_exponential_profile` on the
averaged v_x profile, H = mean free surface of the last quarter of the run), the bulk
packing fraction (mean phi between 2d above the bed top and 2d below the free surface, H/4
on a pile thinner than 8d), h_stop, the resolved restitution, and
the cost (wall seconds of the run, and particle-steps). The reference of each knob is its
most expensive variant (for bins, whose cost is the same, the finest bin).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd
import xarray as xr

from granflow.analysis import fits
from granflow.core import provenance
from granflow.engine import collision, liggghts_run
from granflow.engine.verify import BrokenRunError
from granflow.model import sweep
from granflow.model.material import Material
from granflow.model.scene import Box, Scene, n_for_height
from granflow.reduce.collect import PHI_BULK_MARGIN_D, bulk_phi
from granflow.reduce.profiles import surface_of_phi
from granflow.reduce.scaling import velocity_scale
from granflow.run import chain_run, hstop, hstop_chain, hstop_search
from granflow.run.reduction import reduce_run, scene_profiles
from granflow.run.simulate import FixedController, simulate

#: observables of a row and how their error is measured: relative or absolute
OBSERVABLES = {"v_s": "relative", "xi": "relative", "phi": "absolute",
               "h_stop": "absolute", "restitution": "absolute"}
KINDS = ("gravity", "vibration")


def fmt_dt(dt: float) -> str:
    return f"{dt:.0e}".replace("e-0", "e-")


@dataclass(frozen=True)
class Job:
    """One simulated (or measured) unit of the study: a wildcard value of the workflow."""

    name: str           # e.g. gravity_dt~1e-4_base~8
    kind: str           # gravity | vibration | short | hstop | restitution
    dt: float = math.nan
    base_over_d: float = math.nan


def _c(config: Mapping[str, Any]) -> Mapping[str, Any]:
    return config["convergence"]


def jobs(config: Mapping[str, Any]) -> list[Job]:
    """Every job of the study, without repeats (the default run serves both dt and base)."""
    c = _c(config)
    out: dict[str, Job] = {}
    for kind in KINDS:
        for dt in c["dt"]:
            j = Job(f"{kind}_dt~{fmt_dt(dt)}_base~{c['base_over_d']:g}", kind, dt,
                    c["base_over_d"])
            out.setdefault(j.name, j)
        for base in c["bases_over_d"]:
            j = Job(f"{kind}_dt~{fmt_dt(c['dt_default'])}_base~{base:g}", kind,
                    c["dt_default"], base)
            out.setdefault(j.name, j)
    for dt in c["short_dt"]:
        out.setdefault(f"short_dt~{fmt_dt(dt)}", Job(f"short_dt~{fmt_dt(dt)}", "short", dt,
                                                     c["base_over_d"]))
    for dt in c["hstop_dt"]:
        out.setdefault(f"hstop_dt~{fmt_dt(dt)}", Job(f"hstop_dt~{fmt_dt(dt)}", "hstop", dt,
                                                     c["base_over_d"]))
    out["restitution"] = Job("restitution", "restitution")
    return list(out.values())


def default_job(config: Mapping[str, Any], kind: str) -> Job:
    c = _c(config)
    return Job(f"{kind}_dt~{fmt_dt(c['dt_default'])}_base~{c['base_over_d']:g}", kind,
               c["dt_default"], c["base_over_d"])


def study_config(config: Mapping[str, Any], dt: float, base_over_d: float) -> dict[str, Any]:
    """The config a job's scenes are built from: the convergence base, timing and dt."""
    c = _c(config)
    cfg = copy.deepcopy(dict(config))
    cfg["box"] = {"lx_over_d": base_over_d, "ly_over_d": base_over_d}
    cfg["boxes"] = {}
    t = c["timing"]
    cfg["timing"] = {**cfg["timing"], "dt": dt, "settle_time": t["settle_time"],
                     "tilt_time": t["tilt_time"], "segment_time": t["segment_time"],
                     "max_time": t["transient_time"], "average_time": t["average_time"],
                     "allow_unstable_dt": True}  # probing the stability edge on purpose
    cfg["hstop"] = {**cfg["hstop"], **c["hstop"]}
    cfg["parallel"] = {**cfg["parallel"], "max_ranks": 1}
    return cfg


def job_scene(config: Mapping[str, Any], job: Job) -> Scene:
    """The Scene of a gravity, vibration or short job."""

    c = _c(config)
    cfg = study_config(config, job.dt, job.base_over_d)
    which = c["vibration" if job.kind == "vibration" else "gravity"]
    n = n_for_height(c["h_over_d"], Box(job.base_over_d, job.base_over_d))
    point = sweep.ScenePoint(row="convergence", regime=job.kind, theta=float(which["theta"]),
                             n_paper=0, n=n, gamma=float(which["gamma"]),
                             lambda_over_d=float(c["lambda_over_d"]))
    scene = sweep.scene(cfg, point, mpi_ranks=1)
    if job.kind == "short":
        short = c["short_time"]
        scene = dataclasses.replace(scene, timing=dataclasses.replace(
            scene.timing, segment_time=short, average_time=short, max_time=short))
    return scene


# ---- observables --------------------------------------------------------------------------
def observables(ds, d: float) -> dict[str, float]:
    """v_s, xi (Eq. 7) and the bulk phi of a profiles dataset (granflow.run.reduction.reduce_run)."""

    z = np.asarray(ds["z"].values, dtype=float)
    phi = np.asarray(ds["phi"].values, dtype=float)
    vx = np.asarray(ds["vx"].values, dtype=float)
    if "free_surface" in ds:
        h = float(np.nanmean(ds["free_surface"].values[-max(1, ds["free_surface"].size // 4):]))
    else:  # the same definition on the phi profile
        h = surface_of_phi(z, phi, float(ds.attrs.get("bin_width", z[1] - z[0])))
    # 2d off the bed and the surface (less on a thin pile)
    phi_bulk = bulk_phi(z, phi, h, min(PHI_BULK_MARGIN_D * d, h / 4))
    inside = (z > 0) & (z <= h) & np.isfinite(vx)
    fit = fits.fit_exponential_profile(z[inside] / d, vx[inside] / velocity_scale(d), h / d)
    ok = bool(fit.converged) and math.isfinite(fit.value("xi_over_d"))
    return {"v_s": fit.value("vs_over_sqrt_gd") if ok else math.nan,
            "xi": fit.value("xi_over_d") if ok else math.nan,
            "phi": phi_bulk, "H_over_d": h / d,
            "mean_vx": float(np.nanmean(vx[inside]) / velocity_scale(d)) if inside.any()
            else math.nan}


def _row(job: Job, knob: str, value: float, **kw: Any) -> dict[str, Any]:
    row = {"job": job.name, "kind": job.kind, "knob": knob, "value": float(value),
           "dt": job.dt, "base_over_d": job.base_over_d,
           "v_s": math.nan, "xi": math.nan, "phi": math.nan, "h_stop": math.nan,
           "restitution": math.nan, "wall_seconds": math.nan, "particle_steps": math.nan,
           "simulated_time": math.nan, "status": "ok", "note": ""}
    row.update(kw)
    return row


def _knobs(config: Mapping[str, Any], job: Job) -> list[tuple[str, float]]:
    c = _c(config)
    out = []
    if job.base_over_d == c["base_over_d"] and job.dt in c["dt"]:
        out.append(("dt", job.dt))
    if job.dt == c["dt_default"] and job.base_over_d in c["bases_over_d"]:
        out.append(("base", job.base_over_d))
    return out


def run_scene_job(config: Mapping[str, Any], job: Job, out_dir: str | Path,
                  restart_from: str | Path | None = None,
                  log: Callable[[str], None] = print) -> list[dict[str, Any]]:
    """Simulate and reduce a gravity, vibration or short job; its table rows."""

    c = _c(config)
    out_dir = Path(out_dir)
    scene = job_scene(config, job)
    transient = c["short_time"] if job.kind == "short" else c["timing"]["transient_time"]
    if job.kind == "short":
        transient = 0.0  # one segment from the flowing restart, then one averaged
    knobs = [("short_dt", job.dt)] if job.kind == "short" else _knobs(config, job)
    t0 = time.monotonic()
    try:
        manifest = simulate(scene, out_dir / "run", controller=FixedController(transient),
                            scene_name=job.name, log=log, restart_from=restart_from,
                            reset_timestep=restart_from is not None)
        ds = reduce_run(out_dir / "run" / "manifest.json", out_dir / "profiles.nc",
                        bin_width_over_d=c["bin_width_over_d"])
    except (liggghts_run.LiggghtsError, BrokenRunError) as err:
        log(f"[{job.name}] failed: {err}")
        return [_row(job, k, v, status="failed", note=str(err)[:200],
                     wall_seconds=time.monotonic() - t0) for k, v in knobs]
    obs = observables(ds, scene.d)
    cost = {"wall_seconds": float(manifest["wall_seconds"]),
            "particle_steps": float(manifest["particle_steps"]),
            "simulated_time": float(manifest["simulated_time"])}
    note = f"dt = {scene.dt:.4g} s, N = {scene.n_particles}, H = {obs['H_over_d']:.1f} d"
    rows = [_row(job, k, v, **obs, **cost, note=note) for k, v in knobs]
    if job == default_job(config, job.kind):
        rows += post_rows(config, job, scene, out_dir, manifest, cost)
    for r in rows:
        r.pop("H_over_d", None)
        r.pop("mean_vx", None)
    return rows


def post_rows(config: Mapping[str, Any], job: Job, scene: Scene, out_dir: Path,
              manifest: Mapping[str, Any], cost: Mapping[str, float]) -> list[dict[str, Any]]:
    """Averaging-window and bin-width rows from the default run's dumps (no new simulation)."""

    c = _c(config)
    run_dir = out_dir / "run"
    avg = [s for s in manifest["segments"] if s["index"] in manifest["average_segments"]]
    seg_time = avg[0]["steps"] * scene.dt if avg else scene.timing.segment_time
    t_before = manifest["simulated_time"] - len(avg) * seg_time

    def reduce(segs, bin_over_d):
        t0 = time.monotonic()
        ds = scene_profiles(scene, int(manifest["n_bed"]),
                            [run_dir / s["atom_dump"] for s in segs],
                            [run_dir / s["contact_dump"] for s in segs],
                            bin_width_over_d=bin_over_d, time_series=True)
        return ds, time.monotonic() - t0

    rows = []
    for window in c["average_times"]:
        k = max(1, min(len(avg), round(window / seg_time)))
        ds, _ = reduce(avg[-k:], c["bin_width_over_d"])
        share = (t_before + k * seg_time) / manifest["simulated_time"]
        rows.append(_row(job, "average_time", k * seg_time, **observables(ds, scene.d),
                         wall_seconds=cost["wall_seconds"] * share,
                         particle_steps=cost["particle_steps"] * share,
                         simulated_time=t_before + k * seg_time,
                         note="default run's last segments; cost scaled by simulated time"))
    for width in c["bins_over_d"]:
        ds, extra = reduce(avg, width)
        rows.append(_row(job, "bin_width", width, **observables(ds, scene.d),
                         wall_seconds=cost["wall_seconds"] + extra,
                         particle_steps=cost["particle_steps"],
                         simulated_time=cost["simulated_time"],
                         note="default run's dumps reduced again; cost = run + reduction"))
    return rows


def run_hstop_job(config: Mapping[str, Any], job: Job, out_dir: str | Path,
                  log: Callable[[str], None] = print) -> list[dict[str, Any]]:
    """One h_stop bisection at ``job.dt`` (:func:`granflow.run.chain_run.run_chain`, the
    ``bisection`` protocol: the convergence study's ``hstop`` keys are its keys)."""

    c = _c(config)
    cfg = study_config(config, job.dt, job.base_over_d)
    hs = cfg["hstop"]
    case = sweep.HStopCase(theta=float(c["hstop"]["theta"]), gamma=float(c["hstop"]["gamma"]),
                           lambda_over_d=float(c["lambda_over_d"]))
    n_min, n_max = sweep.hstop_range(cfg)
    t0 = time.monotonic()
    try:
        last = chain_run.run_chain(hstop_chain.chain_of(
            "bisection", out_dir, scene_params=sweep.hstop_scene_params(cfg, case),
            n_min=n_min, n_max=n_max, settings=hs), log=log)
    except liggghts_run.LiggghtsError as err:
        return [_row(job, "hstop_dt", job.dt, status="failed", note=str(err)[:200],
                     wall_seconds=time.monotonic() - t0)]
    record, bracket = hstop.read_step(last)
    res = hstop_search.result(bracket)
    probes = record["probes"]
    steps = sum(p["simulated_time"] for p in probes)
    return [_row(job, "hstop_dt", job.dt, h_stop=float(res.h_stop),
                 wall_seconds=float(sum(p["wall_seconds"] for p in probes)),
                 simulated_time=float(steps),
                 particle_steps=float(sum(p["n"] * p["simulated_time"] for p in probes))
                 / job.dt,
                 status=record["status"],
                 note=f"{len(probes)} probes, {res.kind} +- {res.half_width:.2g} d")]


def run_restitution_job(config: Mapping[str, Any], job: Job,
                        log: Callable[[str], None] = print) -> list[dict[str, Any]]:
    """Bead/bead restitution resolved at each dt of ``convergence.restitution_dt``."""

    c = _c(config)
    material = Material(**config["material"])
    rows = []
    for dt in c["restitution_dt"]:
        t0 = time.monotonic()
        try:
            r = collision.measure_restitution(material, dt, c["impact_speed"])
            e, note, status = float(r.restitution), f"{r.steps_in_contact} steps in contact", "ok"
        except (collision.CollisionError, liggghts_run.LiggghtsError) as err:
            e, note, status = math.nan, str(err)[:200], "failed"
        rows.append(_row(Job(f"restitution_dt~{fmt_dt(dt)}", "restitution", dt), "dt", dt,
                         restitution=e, wall_seconds=time.monotonic() - t0, status=status,
                         note=note))
        log(f"restitution at dt = {dt:g} s: {e:.4f} ({note})")
    return rows


# ---- the table ----------------------------------------------------------------------------
def table(rows: list[Mapping[str, Any]]):
    """One row per (kind, knob, value): observables, cost, and the error against the
    reference of its (kind, knob) group (the most expensive variant; for bins the finest).

    Rows of the restitution job also fill the ``restitution`` column of the flow rows of the
    same dt (the restitution actually resolved at that dt).
    """
    df = pd.DataFrame([dict(r) for r in rows])
    e_by_dt = {float(r["dt"]): r["restitution"] for r in rows
               if r["kind"] == "restitution" and r["status"] == "ok"}
    flow = df["kind"] != "restitution"
    df.loc[flow, "restitution"] = [e_by_dt.get(float(dt), math.nan) for dt in df.loc[flow, "dt"]]
    df["reference"] = False
    for obs in OBSERVABLES:
        df[f"err_{obs}"] = math.nan
    df["cost_ratio"] = math.nan
    for _, group in df.groupby(["kind", "knob"], sort=False):
        ok = group[group["status"].isin(["ok", "converged", "below_range", "above_range"])]
        if ok.empty:
            continue
        knob, kind = group["knob"].iloc[0], group["kind"].iloc[0]
        if knob == "bin_width":  # same cost: the finest bin
            ref = ok["value"].idxmin()
        elif kind == "restitution":  # the smallest dt
            ref = ok["dt"].idxmin()
        else:  # the most particle-steps (wall seconds are noisy on a shared machine)
            ref = ok["particle_steps"].fillna(ok["wall_seconds"]).idxmax()
        df.loc[ref, "reference"] = True
        for obs, how in OBSERVABLES.items():
            r = df.loc[ref, obs]
            diff = (df.loc[group.index, obs] - r).abs()
            df.loc[group.index, f"err_{obs}"] = diff / abs(r) if how == "relative" else diff
        rc = df.loc[ref, "wall_seconds"]
        df.loc[group.index, "cost_ratio"] = df.loc[group.index, "wall_seconds"] / rc
    return df.sort_values(["kind", "knob", "value"]).reset_index(drop=True)


def to_dataset(df, attrs: Mapping[str, Any] | None = None):
    """The table as an xarray Dataset on a ``run`` dimension (for the .nc output)."""
    ds = xr.Dataset.from_dataframe(df.reset_index(drop=True).rename_axis("run"))
    units = {"dt": "s", "base_over_d": "d", "v_s": "sqrt(g d)", "xi": "d", "phi": "1",
             "h_stop": "d", "restitution": "1", "wall_seconds": "s", "particle_steps": "1",
             "simulated_time": "s"}
    for k, u in units.items():
        if k in ds:
            ds[k].attrs["units"] = u
    for obs, how in OBSERVABLES.items():
        ds[f"err_{obs}"].attrs["long_name"] = (
            f"{how} error of {obs} against the reference of its (kind, knob) group")
    for k in ("reference",):
        ds[k] = ds[k].astype("int8")
    ds.attrs.update({k: json.dumps(v) if not isinstance(v, str) else v
                     for k, v in (attrs or {}).items()})
    return ds


def plot(df, path: str | Path) -> None:
    """Error against cost, one panel per observable, one series per (kind, knob)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [o for o in OBSERVABLES if df[f"err_{o}"].notna().any()] or ["v_s"]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.8), squeeze=False)
    for ax, obs in zip(axes[0], panels):
        for (kind, knob), g in df.groupby(["kind", "knob"], sort=False):
            g = g[g[f"err_{obs}"].notna() & g["wall_seconds"].notna() & ~g["reference"]]
            if g.empty:
                continue
            g = g.sort_values("wall_seconds")
            err = g[f"err_{obs}"].clip(lower=1e-5)  # an exact match drawn at 1e-5
            ax.plot(g["wall_seconds"], err, "o-", ms=4, label=f"{kind}: {knob}")
            for _, r in g.iterrows():
                ax.annotate(f"{r['value']:.3g}", (r["wall_seconds"], max(r[f"err_{obs}"], 1e-5)),
                            fontsize=6, xytext=(2, 2), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("cost (wall s, 1 rank)")
        how = OBSERVABLES[obs]
        ax.set_ylabel(f"{'|Δ|/|ref|' if how == 'relative' else '|Δ|'} of {obs}")
        ax.set_title(obs)
    axes[0][0].legend(fontsize=6)
    fig.suptitle("granflow convergence: error against the most expensive variant of each "
                 "knob (the reference itself, error 0, is not shown)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_outputs(rows: list[Mapping[str, Any]], csv: str | Path, nc: str | Path,
                  png: str | Path, attrs: Mapping[str, Any] | None = None):

    df = table(rows)
    Path(csv).parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(csv, index=False)
    provenance.write_dataset(to_dataset(df, attrs), nc)
    plot(df, png)
    return df


def job_json(rows: list[Mapping[str, Any]]) -> str:
    def clean(v: Any) -> Any:
        return None if isinstance(v, float) and not math.isfinite(v) else v

    return json.dumps([{k: clean(v) for k, v in r.items()} for r in rows], indent=1)


def load_rows(paths: list[str | Path]) -> list[dict[str, Any]]:
    out = []
    for p in paths:
        for r in json.loads(Path(p).read_text()):
            out.append({k: (math.nan if v is None else v) for k, v in r.items()})
    return out


__all__ = ["Job", "jobs", "default_job", "study_config", "job_scene", "observables",
           "run_scene_job", "run_hstop_job", "run_restitution_job", "table", "to_dataset",
           "plot", "write_outputs"]
