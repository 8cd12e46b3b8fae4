"""The tables of a finished ``snakemake phase`` (docs/explanation/phase.md): each chain's Γa with its
bracket, per point the mean ± s.d. over seeds, the cost, and where the h_stop(θ, Γ) chains
put the jamming line of the diagram's h (granflow.run.phase.hstop_crossings).

    .venv/bin/python benchmarks/phase_table.py results/phase/phase.nc results/hstop/hstop.nc
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import xarray as xr

from granflow.run.phase import hstop_crossings, theta_c_at


def chain_rows(ds: xr.Dataset) -> list[str]:
    """One markdown row per point (h, θ, protocol): each seed's Γa [bracket], and the point's
    mean ± s.d. over the seeds as phase.nc holds it (``point_gamma_a``, ``_std``)."""
    out = []
    for k in range(ds.sizes["point"]):
        h, theta, protocol = (ds[f"point_{v}"].values[k] for v in ("h_over_d", "theta",
                                                                    "protocol"))
        mine = ((ds["h_over_d"] == h) & (ds["theta"] == theta)
                & (ds["protocol"] == protocol)).values
        chains = ds.isel(chain=np.flatnonzero(mine)).sortby("seed")
        cells, probes = [], []
        for i in range(chains.sizes["chain"]):
            c = chains.isel(chain=i)
            kind = str(c["kind"].values)
            cells.append(f"seed {int(c['seed'])}: {float(c['gamma_a']):.3f} "
                         f"[{float(c['gamma_lo']):.3f}, {float(c['gamma_hi']):.3f}]"
                         + ("" if kind == "value" else f" ({kind})"))
            probes.append(f"{int(c['n_probes'])} ({int(c['n_undecided'])})")
        mean, sd = float(ds["point_gamma_a"].values[k]), float(ds["point_gamma_a_std"].values[k])
        spread = f"{mean:.3f} ± {sd:.3f}" if math.isfinite(sd) else "n/a"
        out.append(f"| {float(h):g} | {float(theta):g} | {protocol} | {'; '.join(cells)} | "
                   f"{spread} | {', '.join(probes)} |")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("phase", type=Path)
    ap.add_argument("hstop", type=Path, nargs="?")
    args = ap.parse_args()
    ds = xr.open_dataset(args.phase)
    print("| h/d | θ (°) | protocol | Γa [bracket] per seed | mean ± s.d. | probes (undecided) |")
    print("|---|---|---|---|---|---|")
    print("\n".join(chain_rows(ds)))
    width = (ds["gamma_hi"] - ds["gamma_lo"]) / ds["gamma_a"]
    ok = ds["kind"] == "value"
    core = float(ds["core_seconds"].sum())
    names, counts = np.unique(ds["status"].values, return_counts=True)
    statuses = ", ".join(f"{int(c)} {s}" for s, c in zip(names, counts))
    print(f"\n{ds.sizes['chain']} chains, {int(ds['n_probes'].sum())} probes "
          f"({int(ds['n_undecided'].sum())} undecided); statuses "
          f"{statuses}; bracket width / Γa "
          f"at most {float(width.where(ok).max()):.3f}; core-seconds {core:.0f} "
          f"({core / 3600:.2f} core-h); simulated time per chain "
          f"{float(ds['simulated_time'].min()):.2f}–{float(ds['simulated_time'].max()):.2f} s")
    for protocol in ("rest", "flow"):
        sel = ds["protocol"] == protocol
        if bool(sel.any()):
            w = ds["core_seconds"].where(sel, drop=True)
            print(f"one chain {protocol}: {float(w.min()):.0f}–{float(w.max()):.0f} core-s")
    if args.hstop is None:
        return
    hs = xr.open_dataset(args.hstop)
    for h in sorted({float(v) for v in ds["h_over_d"].values}):
        tc = theta_c_at(hs, h)
        print(f"\nh = {h:g}d: θc from the Γ = 0 chains: "
              + ("none bracketed" if tc is None else
                 f"{tc['theta_c']:.2f}° (between {tc['theta_lo']:g} and {tc['theta_hi']:g}°, "
                 f"{tc['n']} seed(s))"))
        for c in hstop_crossings(hs, h):
            print(f"  θ = {c['theta']:g}°, seed {c['seed']}: {c['kind']} Γ = {c['gamma']:.3f} "
                  f"[{c['gamma_lo']:.3f}, {c['gamma_hi']:.3f}]")


if __name__ == "__main__":
    main()
