"""Benchmark of the dump reduction: throughput relative to ``wc -l`` and peak memory.

Generates (or takes, with ``--file``) a LIGGGHTS ``dump custom`` text file of at least
``--size-gb`` GB, runs ``wc -l`` on it and :func:`granflow.reduce.profiles.depth_profiles` (profiles,
phase-resolved vy and time series in one pass) in the same run, and prints the throughputs,
their ratio and the peak resident memory (``resource.getrusage``). The generated file is
deleted afterwards unless ``--keep``. Nothing here is committed but this script.

``--binary`` writes the same snapshots also in LIGGGHTS' binary ``dump custom`` format (what the
scenes write since the binary dumps) and reduces that file too, in the same run; the cost of
the reduction per simulated second follows from the snapshots per second of the scenes (4 per
vibration period of 24.5 ms = 163 per simulated second).

    .venv/bin/python benchmarks/reduce_benchmark.py --size-gb 1.0 --workdir /tmp --binary
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from granflow.engine.dump import ATOM_COLUMNS, binary_snapshot, format_snapshot, iter_snapshots
from granflow.reduce.profiles import depth_profiles

D, LAM, RHO = 0.006, 0.018, 2500.0


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kB


def make_snapshot_text(n_flow: int, seed: int = 0) -> tuple[str, int]:
    """Body-less template: one snapshot of a 20d x 100d base with n_flow beads and a bed."""
    rng = np.random.default_rng(seed)
    Lx, Ly = 100 * D, 20 * D
    nb = int(0.45 * Lx * Ly / (np.pi * LAM ** 2 / 4))
    h = n_flow / (0.58 * Lx * Ly / (np.pi / 6 * D ** 3)) * 1.0
    z = np.concatenate([np.full(nb, LAM / 2), LAM + rng.uniform(0, h, n_flow)])
    n = nb + n_flow
    cols = {"id": np.arange(1, n + 1), "type": np.r_[np.full(nb, 2), np.ones(n_flow)],
            "x": rng.uniform(0, Lx, n), "y": rng.uniform(0, Ly, n), "z": z,
            "vx": np.r_[np.zeros(nb), 0.5 * (z[nb:] - LAM) / h + rng.normal(0, .05, n_flow)],
            "vy": np.r_[np.zeros(nb), rng.normal(0, .05, n_flow)],
            "vz": np.r_[np.zeros(nb), rng.normal(0, .05, n_flow)],
            "radius": np.r_[np.full(nb, LAM / 2), np.full(n_flow, D / 2)]}
    box = [[0, Lx], [0, Ly], [0, LAM + h + D]]
    text = format_snapshot(0, cols, box, fmt="%.6g")
    return text, n


def generate(path: Path, size_gb: float, n_flow: int) -> int:
    text, _ = make_snapshot_text(n_flow)
    head, body = text.split("\n", 2)[0], text.split("\n", 2)[2]
    step, written, k = 1000, 0, 0
    with open(path, "w") as fh:
        while written < size_gb * 1e9:
            chunk = f"{head}\n{k * step}\n{body}"
            fh.write(chunk)
            written += len(chunk)
            k += 1
    return k


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file", type=Path, help="existing dump file to reduce")
    ap.add_argument("--size-gb", type=float, default=1.0)
    ap.add_argument("--n-flow", type=int, default=62500)
    ap.add_argument("--workdir", type=Path, default=Path(tempfile.gettempdir()))
    ap.add_argument("--keep", action="store_true")
    ap.add_argument("--binary", action="store_true",
                    help="also reduce the same snapshots from a binary dump")
    args = ap.parse_args(argv)

    made = args.file is None
    path = args.file or args.workdir / "granflow_reduce_benchmark.dump"
    t0 = time.perf_counter()
    if made:
        generate(path, args.size_gb, args.n_flow)
    t_gen = time.perf_counter() - t0
    size = path.stat().st_size
    mem0 = _peak_mb()
    try:
        t0 = time.perf_counter()
        lines = int(subprocess.run(["wc", "-l", str(path)], capture_output=True, text=True,
                                   check=True).stdout.split()[0])
        t_wc = time.perf_counter() - t0
        t0 = time.perf_counter()
        ds = depth_profiles(path, z0=LAM, bin_width=D / 4, density=RHO, dt=1e-5, bed_type=2,
                            steps_per_period=4000, samples_per_period=4)
        t_red = time.perf_counter() - t0
        if args.binary:
            bpath = path.with_suffix(".bin")
            with open(bpath, "wb") as fh:
                fh.writelines(binary_snapshot(s.timestep, {k: s[k] for k in ATOM_COLUMNS}, s.box)
                              for s in iter_snapshots(path))
            t0 = time.perf_counter()
            depth_profiles(bpath, z0=LAM, bin_width=D / 4, density=RHO, dt=1e-5, bed_type=2,
                           steps_per_period=4000, samples_per_period=4)
            t_bin = time.perf_counter() - t0
            bsize = bpath.stat().st_size
            bpath.unlink()
    finally:
        if made and not args.keep:
            path.unlink()
    res = {"file_gb": size / 1e9, "lines": lines, "snapshots": ds.attrs["n_samples"],
           "generated": made, "generate_s": round(t_gen, 2) if made else None,
           "wc_l_s": round(t_wc, 3), "wc_l_GB_per_s": round(size / 1e9 / t_wc, 3),
           "reduce_s": round(t_red, 2), "reduce_GB_per_s": round(size / 1e9 / t_red, 4),
           "reduce_time_over_wc_time": round(t_red / t_wc, 1),
           "reduce_Mlines_per_s": round(lines / 1e6 / t_red, 3),
           "peak_rss_MB_before_reduce": round(mem0, 1), "peak_rss_MB": round(_peak_mb(), 1),
           "python": sys.version.split()[0], "cpus": os.cpu_count()}
    if args.binary:
        per_snap = t_bin / ds.attrs["n_samples"]
        res.update({"binary_file_gb": round(bsize / 1e9, 3), "binary_reduce_s": round(t_bin, 2),
                    "binary_reduce_GB_per_s": round(bsize / 1e9 / t_bin, 4),
                    "text_over_binary_time": round(t_red / t_bin, 2),
                    "binary_s_per_snapshot_per_1e5_beads": round(per_snap * 1e5 / args.n_flow, 4),
                    "binary_reduce_s_per_simulated_s_per_1e5_beads":
                        round(per_snap * 4 / 0.0245 * 1e5 / args.n_flow, 2)})
    print(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
