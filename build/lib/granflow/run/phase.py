"""Fig. 1's Gamma chains on the chain machine, and the phase dataset they make.

A chain is a pile of fixed height h at one angle theta below theta_c, one protocol and one
seed (:class:`granflow.model.phase.PhaseChain`): a :class:`GammaChain`, whose plan is the
bisection along Gamma :class:`granflow.run.chain.GammaPlan`, run step by step by
:func:`granflow.run.chain_run.run_chain`. Each probe is an h_stop probe at fixed N: a run of
at most ``hstop.probe_time`` s with the h_stop :class:`granflow.run.hstop.ProbeController`
(the verdict of :func:`granflow.run.hstop_search.sequential_verdict`: flowing, arrested or
undecided); a Gamma > 0 probe has the moving base (the vibration fix), a Gamma = 0 probe none.

* from rest: the first probe settles and tilts a fresh pile to theta without vibration; each
  later probe continues from the last restart of the largest Gamma seen arrested and raises
  Gamma to its own value;
* from flow: the first probe launches a fresh pile at ``phase.gamma_max`` (the h_stop probes'
  launch, ``timing.launch_theta``); each later probe continues from the last restart of the
  smallest Gamma seen flowing and lowers Gamma to its own value.

:func:`summary` gives a finished chain's Gamma_a, :func:`collect` the dataset of all, and
:func:`hstop_crossings` and :func:`theta_c_at` where the h_stop(theta, Gamma) chains put the
jamming line of the diagram's h.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import xarray as xr

from granflow.model import phase as gphase
from granflow.model.scene import Scene
from granflow.run import chain, chain_run
from granflow.run.chain_run import Log, ProbeChain, Runner, simulate_probe
from granflow.run.hstop import ProbeController

GAMMA = chain.GammaPlan.PROTOCOL


@dataclass(frozen=True)
class GammaChain(ProbeChain):
    """One chain of the phase diagram in ``root``: ``config`` is
    :func:`granflow.model.phase.chain_config` (its ``phase`` search keys and its ``hstop``
    probe keys, what its scenes are made of), ``chain`` the configured chain, ``gamma_plan``
    its search (:meth:`of` parses it once)."""

    root: Path
    config: Mapping[str, Any]
    chain: gphase.PhaseChain
    gamma_plan: chain.GammaPlan
    mpi_ranks: int = 1
    runner: Runner = field(default=simulate_probe)
    name: str = "phase"
    allow_undecided: bool = True

    @classmethod
    def of(cls, root: str | Path, config: Mapping[str, Any], phase_chain: gphase.PhaseChain,
           **kw: Any) -> "GammaChain":
        """The chain of ``phase_chain`` under ``config``, its plan parsed once."""
        ph = config["phase"]
        plan = chain.GammaPlan(start=phase_chain.protocol, gamma_min=float(ph["gamma_min"]),
                               gamma_max=float(ph["gamma_max"]),
                               tolerance=float(ph["tolerance"]),
                               max_probes=int(ph["max_probes"]))
        return cls(root=Path(root), config=config, chain=phase_chain, gamma_plan=plan, **kw)

    @property
    def settings(self) -> dict[str, Any]:
        """What its probes depend on besides its scene: recorded in every step, and a chain
        resumed under others starts afresh (a larger ``max_probes`` continues it)."""
        plan, hs = self.gamma_plan, self.config["hstop"]
        return {"start": plan.start, "gamma_min": plan.gamma_min, "gamma_max": plan.gamma_max,
                "tolerance": plan.tolerance, **{k: hs[k] for k in gphase.PROBE_KEYS}}

    @property
    def max_probes(self) -> int:
        return self.gamma_plan.max_probes

    def first_record(self, log: Log) -> dict[str, Any]:
        plan = self.gamma_plan
        log(f"plan: {plan.start} start, Gamma in [{plan.gamma_min:g}, {plan.gamma_max:g}] "
            f"to {100 * plan.tolerance:g} %")
        return {"protocol": GAMMA, "plan": plan.to_dict(), "settings": self.settings,
                "probes": [], "status": "probing"}

    def plan(self, last: chain_run.Step) -> chain.GammaPlan:
        return self.gamma_plan  # the config's probe cap, not the recorded one

    def scene(self, nxt: chain.NextProbe) -> Scene:
        return gphase.scene(self.config, self.chain, nxt.x, nxt.source is None,
                            mpi_ranks=self.mpi_ranks)

    def controller(self) -> ProbeController:
        hs = self.config["hstop"]
        return ProbeController(threshold=hs["threshold"], window=hs["window"],
                               probe_time=hs["probe_time"])

    def height_window(self, scene: Scene) -> float:
        return float(self.config["hstop"]["window"])


def summary(step_json: str | Path, *, chain: Mapping[str, Any],
            mpi_ranks: int = 1) -> dict[str, Any]:
    """Gamma_a of a finished chain (value +- half width, or a bound), its bracket and cost."""
    last = chain_run.read_step(step_json, GAMMA)
    b = last.plan.bracket(last.probes)
    gamma_a, half_width = b.estimate(lambda p: p.x)
    zero = b.kind == "zero"
    probes = last.record["probes"]
    wall = sum(p["wall_seconds"] for p in probes)
    return {**{k: chain[k] for k in ("h_over_d", "theta", "protocol", "seed",
                                     "lambda_over_d")},
            "status": last.status, "kind": b.kind, "gamma_a": gamma_a,
            "half_width": half_width,
            "gamma_lo": 0.0 if zero else (b.arrested.x if b.arrested else math.nan),
            "gamma_hi": 0.0 if zero else (b.flowing.x if b.flowing else math.nan),
            "n_probes": b.n_probes, "n_undecided": b.n_undecided,
            "simulated_time": sum(p["simulated_time"] for p in probes),
            "wall_seconds": wall, "core_seconds": wall * mpi_ranks, "probes": probes}


KIND_DOC = ("value (gamma_a +- half_width), zero (flows without vibration: gravity-driven), "
            "upper_bound (flowing at gamma_min: gamma_a < gamma_hi), lower_bound (arrested at "
            "gamma_max, or the flow start arrested: gamma_a > gamma_lo), undecided (the start "
            "probe undecided), pending (the search ended before it converged)")


def collect(summaries: Sequence[Mapping[str, Any]], *, theta_c: float) -> xr.Dataset:
    """The phase dataset: one ``chain`` per (h, theta, protocol, seed), and one ``point`` per
    (h, theta, protocol) with the mean and spread over the realizations (seeds)."""
    def col(key: str, dtype: Any = float) -> np.ndarray:
        return np.array([np.nan if s[key] is None else s[key] for s in summaries], dtype=dtype)

    one = {"units": "1"}
    ds = xr.Dataset(
        {"gamma_a": ("chain", col("gamma_a"), {**one, "long_name": "vibration-driven "
                     "boundary Gamma_a: the smallest relative acceleration at which the pile "
                     "flows (midpoint of the bracket)"}),
         "half_width": ("chain", col("half_width"), {**one, "long_name":
                        "half width of the final Gamma bracket"}),
         "gamma_lo": ("chain", col("gamma_lo"), {**one, "long_name":
                      "largest Gamma probed arrested (bracket's lower end)"}),
         "gamma_hi": ("chain", col("gamma_hi"), {**one, "long_name":
                      "smallest Gamma probed flowing (bracket's upper end)"}),
         "kind": ("chain", np.array([str(s["kind"]) for s in summaries], dtype=str),
                  {**one, "long_name": KIND_DOC}),
         "status": ("chain", np.array([str(s["status"]) for s in summaries], dtype=str),
                    {**one, "long_name": "end status of the search "
                     "(granflow.run.chain.STATUSES)"}),
         "n_probes": ("chain", col("n_probes", int), {**one, "long_name": "probes run"}),
         "n_undecided": ("chain", col("n_undecided", int), {**one, "long_name":
                         "probes undecided at hstop.probe_time (they moved no end)"}),
         "simulated_time": ("chain", col("simulated_time"), {"units": "s", "long_name":
                            "simulated time of all probes"}),
         "wall_seconds": ("chain", col("wall_seconds"), {"units": "s", "long_name":
                          "wall time of all probes"}),
         "core_seconds": ("chain", col("core_seconds"), {"units": "s", "long_name":
                          "core time of all probes (wall x MPI ranks)"})},
        coords={"h_over_d": ("chain", col("h_over_d"), {**one, "long_name": "pile height h/d"}),
                "theta": ("chain", col("theta"), {"units": "degree", "long_name": "tilt"}),
                "protocol": ("chain", np.array([str(s["protocol"]) for s in summaries],
                                               dtype=str),
                             {**one, "long_name": "rest (Gamma raised on a settled pile: "
                              "Gamma_start) or flow (Gamma lowered on a flowing pile: "
                              "Gamma_stop)"}),
                "seed": ("chain", col("seed", int), {**one, "long_name": "bed realization"})})
    # ---- per point: mean and spread over the realizations with a value ----------------
    keys = sorted({(s["h_over_d"], s["theta"], s["protocol"]) for s in summaries})
    mean, spread, n_real, lo, hi, n_chains = [], [], [], [], [], []
    for h, theta, protocol in keys:
        mine = [s for s in summaries if (s["h_over_d"], s["theta"], s["protocol"]) ==
                (h, theta, protocol)]
        vals = [s["gamma_a"] for s in mine if s["kind"] in ("value", "zero")]
        mean.append(float(np.mean(vals)) if vals else math.nan)
        spread.append(float(np.std(vals, ddof=1)) if len(vals) > 1 else math.nan)
        n_real.append(len(vals))
        n_chains.append(len(mine))
        los = [s["gamma_lo"] for s in mine if s["kind"] in ("value", "zero")]
        his = [s["gamma_hi"] for s in mine if s["kind"] in ("value", "zero")]
        lo.append(float(min(los)) if los else math.nan)
        hi.append(float(max(his)) if his else math.nan)
    ds = ds.assign({
        "point_gamma_a": ("point", np.array(mean), {**one, "long_name": "Gamma_a, mean over "
                          "the realizations with a value"}),
        "point_gamma_a_std": ("point", np.array(spread), {**one, "long_name": "standard "
                              "deviation of Gamma_a over the realizations (NaN with one)"}),
        "point_gamma_lo": ("point", np.array(lo), {**one, "long_name":
                           "smallest bracket lower end over the realizations"}),
        "point_gamma_hi": ("point", np.array(hi), {**one, "long_name":
                           "largest bracket upper end over the realizations"}),
        "n_realizations": ("point", np.array(n_real, dtype=int), {**one, "long_name":
                           "realizations (seeds) with a value"}),
        "n_chains": ("point", np.array(n_chains, dtype=int), {**one, "long_name":
                     "chains (seeds) run"})})
    ds = ds.assign_coords(
        point_h_over_d=("point", np.array([k[0] for k in keys], dtype=float),
                        {**one, "long_name": "pile height h/d"}),
        point_theta=("point", np.array([k[1] for k in keys], dtype=float),
                     {"units": "degree", "long_name": "tilt"}),
        point_protocol=("point", np.array([k[2] for k in keys], dtype=str),
                        {**one, "long_name": "rest or flow"}))
    ds.attrs.update(title="granflow phase diagram: the vibration-driven boundary Gamma_a(theta)"
                          " of piles of fixed height (Fig. 1 measured)",
                    theta_c=float(theta_c), theta_c_units="degree")
    return ds


# ---- the jamming line at the diagram's h from the h_stop(theta, Gamma) chains -------------
def _side(kind: str, h_stop: float, half_width: float, h: float) -> int | None:
    """+1: h_stop above h (a pile of h arrests), -1: below (it flows), 0: h_stop = h within
    the chain's bracket, None: the chain does not say."""
    if kind == "value" and math.isfinite(h_stop):
        hw = half_width if math.isfinite(half_width) else 0.0
        if abs(h_stop - h) <= hw:
            return 0
        return 1 if h_stop > h else -1
    if kind == "lower_bound" and math.isfinite(h_stop) and h_stop >= h:
        return 1
    if kind == "upper_bound" and math.isfinite(h_stop) and h_stop <= h:
        return -1
    return None


def _hstop_rows(hstop: xr.Dataset, lambda_over_d: float | None) -> list[dict[str, Any]]:
    n = hstop.sizes.get("case", 0)
    seeds = hstop["seed"].values if "seed" in hstop.coords else np.ones(n, dtype=int)
    rows = []
    for i in range(n):
        lam = float(hstop["lambda_over_d"].values[i])
        if lambda_over_d is not None and abs(lam - lambda_over_d) > 1e-9:
            continue
        rows.append({"theta": float(hstop["theta"].values[i]),
                     "gamma": float(hstop["gamma"].values[i]), "seed": int(seeds[i]),
                     "kind": str(hstop["kind"].values[i]),
                     "h_stop": float(hstop["h_stop_over_d"].values[i]),
                     "half_width": float(hstop["half_width_over_d"].values[i])})
    return rows


def hstop_crossings(hstop: xr.Dataset, h_over_d: float,
                    lambda_over_d: float | None = None) -> list[dict[str, Any]]:
    """Where the h_stop(theta, Gamma) chains put the jamming line of a pile of ``h_over_d``.

    For each (theta, seed), along Gamma: a chain whose h_stop bracket holds h is a point of
    the line (``kind = "at_h"``, Gamma exact); two neighbouring Gammas with h_stop on either
    side of h bracket it (``kind = "between"``: Gamma linearly interpolated between them, the
    bracket [gamma_lo, gamma_hi]). Rows: theta, gamma, gamma_lo, gamma_hi, seed, kind.
    """
    rows = _hstop_rows(hstop, lambda_over_d)
    out: list[dict[str, Any]] = []
    for theta, seed in sorted({(r["theta"], r["seed"]) for r in rows}):
        line = sorted((r for r in rows if r["theta"] == theta and r["seed"] == seed),
                      key=lambda r: r["gamma"])
        sides = [_side(r["kind"], r["h_stop"], r["half_width"], h_over_d) for r in line]
        for r, s in zip(line, sides):
            if s == 0:
                out.append({"theta": theta, "gamma": r["gamma"], "gamma_lo": r["gamma"],
                            "gamma_hi": r["gamma"], "seed": seed, "kind": "at_h"})
        for (a, sa), (b, sb) in zip(zip(line, sides), zip(line[1:], sides[1:])):
            if sa == 1 and sb == -1:
                ha, hb = a["h_stop"], b["h_stop"]
                f = (ha - h_over_d) / (ha - hb) if (a["kind"] == b["kind"] == "value"
                                                    and ha != hb) else 0.5
                out.append({"theta": theta, "gamma": a["gamma"] + f * (b["gamma"] - a["gamma"]),
                            "gamma_lo": a["gamma"], "gamma_hi": b["gamma"], "seed": seed,
                            "kind": "between"})
    return out


def theta_c_at(hstop: xr.Dataset, h_over_d: float, lambda_over_d: float | None = None,
               gamma: float = 0.0) -> dict[str, float] | None:
    """The critical angle of a pile of ``h_over_d`` at ``gamma`` from the h_stop chains: where
    h_stop(theta) crosses h (linear between the two neighbouring angles, averaged over the
    seeds that cross), with its bracket; None when no chain pair brackets it."""
    rows = [r for r in _hstop_rows(hstop, lambda_over_d) if abs(r["gamma"] - gamma) < 1e-9]
    found = []
    for seed in sorted({r["seed"] for r in rows}):
        line = sorted((r for r in rows if r["seed"] == seed), key=lambda r: r["theta"])
        sides = [_side(r["kind"], r["h_stop"], r["half_width"], h_over_d) for r in line]
        for r, s in zip(line, sides):
            if s == 0:
                found.append((r["theta"], r["theta"], r["theta"]))
        for (a, sa), (b, sb) in zip(zip(line, sides), zip(line[1:], sides[1:])):
            if sa == 1 and sb == -1:
                ha, hb = a["h_stop"], b["h_stop"]
                f = (ha - h_over_d) / (ha - hb) if (a["kind"] == b["kind"] == "value"
                                                    and ha != hb) else 0.5
                found.append((a["theta"] + f * (b["theta"] - a["theta"]), a["theta"],
                              b["theta"]))
    if not found:
        return None
    return {"theta_c": float(np.mean([f[0] for f in found])),
            "theta_lo": float(min(f[1] for f in found)),
            "theta_hi": float(max(f[2] for f in found)), "n": len(found)}
