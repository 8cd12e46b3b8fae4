"""Replay the stored h_stop probes of a finished run: the sequential verdict against the probe rule.

Every probe directory of ``<results>/hstop`` (``probe~N`` with ``state.json`` and its segments'
``segNNNN.ts.nc``) is replayed as its :class:`granflow.run.hstop.ProbeController` ran it: after
each segment, on the bulk ``mean_vx`` since the pile settled. The probe rule
(:func:`granflow.run.hstop_search.classify_probe`) must give the stored verdict; the
sequential verdict (:func:`granflow.run.hstop_search.sequential_verdict`) must give the same
verdict, never a flowing one earlier. Prints one line per probe and the disagreements.
``--extract FILE`` also writes the probes' series (netCDF, compressed; velocities float32) for
``tests/test_hstop_replay.py``.

    .venv/bin/python benchmarks/hstop_replay.py [results] [--extract tests/data/hstop_probes.nc]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import xarray as xr

from granflow.core.atomic import replacing
from granflow.run.hstop_search import classify_probe, sequential_verdict, verdict_after_segments

D = 0.006  # m, the default config's bead diameter
THRESHOLD, WINDOW = 0.01, 0.49  # hstop.threshold, hstop.window of the quick preset


def load_probe(run_dir: Path) -> dict | None:
    """Series since settling, segment ends and stored verdict of one probe (None: unfinished)."""
    state = json.loads((run_dir / "state.json").read_text())
    if not state.get("segments") or not state.get("verdict"):
        return None
    parts = [xr.open_dataset(run_dir / f"seg{s['index']:04d}.ts.nc")["mean_vx"].load()
             for s in state["segments"]]
    vx = xr.concat(parts, "time")
    t0 = state["t_settled"] if state["t_settled"] > 0 else -np.inf
    vx = vx.sel(time=slice(t0 + 1e-12, None))
    v = state["verdict"]
    word = ("flowing" if v["flowing"] else "arrested") if v["decided"] else "undecided"
    # a restarted probe's series keeps the clock of its source: its segments end where
    # their own series end
    ends = np.array([float(part["time"].values[-1]) for part in parts])
    return {"time": vx["time"].values, "mean_vx": vx.values, "ends": ends[ends > t0],
            "stored": word}


def replay(time: np.ndarray, mean_vx: np.ndarray, ends: np.ndarray, rule) -> tuple[str, float]:
    """(verdict, time it was given) of ``rule`` judged after each segment."""
    ts = xr.Dataset({"mean_vx": ("time", np.asarray(mean_vx, dtype=float))},
                    coords={"time": np.asarray(time, dtype=float)})
    return verdict_after_segments(ts, ends, rule, d=D, threshold=THRESHOLD, window=WINDOW)


def disagreements(probes: dict[str, dict]) -> list[str]:
    """One line per probe where the rules disagree (or the probe rule misses the stored
    verdict, or the sequential verdict says flowing earlier)."""
    bad = []
    for name, p in probes.items():
        old, t_old = replay(p["time"], p["mean_vx"], p["ends"], classify_probe)
        new, t_new = replay(p["time"], p["mean_vx"], p["ends"], sequential_verdict)
        if old != p["stored"] or new != old or (new == "flowing" and t_new < t_old):
            bad.append(f"{name}: stored {p['stored']}, probe rule {old} at {t_old:.2f} s, "
                       f"sequential {new} at {t_new:.2f} s")
    return bad


def collect(results: Path) -> dict[str, dict]:
    """The probes the chains' step files record as finished, by case/probe~N."""
    out = {}
    for chain in sorted((results / "hstop").glob("theta~*/gamma~*/dl~*")):
        steps = sorted(chain.glob("step~*.json"), key=lambda p: int(p.stem.split("~")[1]))
        if not steps:
            continue
        for probe in json.loads(steps[-1].read_text())["probes"]:
            run_dir = chain / f"probe~{probe['n']}"
            p = load_probe(run_dir)
            if p is not None:
                out[str(run_dir.relative_to(results / "hstop"))] = p
    return out


def to_dataset(probes: dict[str, dict]) -> xr.Dataset:
    """Probes padded to one ``sample`` and one ``segment`` dimension (NaN beyond each end)."""
    names = list(probes)
    n_s = max(p["time"].size for p in probes.values())
    n_g = max(p["ends"].size for p in probes.values())

    def pad(key: str, size: int) -> np.ndarray:
        out = np.full((len(names), size), np.nan, dtype=np.float32 if key == "mean_vx" else float)
        for i, k in enumerate(names):
            out[i, :probes[k][key].size] = probes[k][key]
        return out

    return xr.Dataset(
        {"time": (("probe", "sample"), pad("time", n_s), {"units": "s"}),
         "mean_vx": (("probe", "sample"), pad("mean_vx", n_s),
                     {"units": "m/s", "long_name": "bulk mean x velocity since settling"}),
         "segment_end": (("probe", "segment"), pad("ends", n_g),
                         {"units": "s", "long_name": "when the controller judged the probe"}),
         "stored_verdict": ("probe", np.array([probes[k]["stored"] for k in names]),
                            {"units": "1"})},
        coords={"probe": ("probe", np.array(names), {"units": "1"})},
        attrs={"d": D, "threshold": THRESHOLD, "window": WINDOW,
               "source": "h_stop probes of a default run (quick preset, seed 1), "
                         "benchmarks/hstop_replay.py --extract"})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="?", default="results", type=Path)
    ap.add_argument("--extract", type=Path)
    args = ap.parse_args()
    probes = collect(args.results)
    for name, p in probes.items():
        new, t_new = replay(p["time"], p["mean_vx"], p["ends"], sequential_verdict)
        old, t_old = replay(p["time"], p["mean_vx"], p["ends"], classify_probe)
        t_start = p["ends"][0] - WINDOW  # the probe's own clock: 0 where it (re)started
        print(f"{name:42s} stored {p['stored']:9s} rule {old:9s} {t_old - t_start:5.2f} s  "
              f"sequential {new:9s} {t_new - t_start:5.2f} s")
    bad = disagreements(probes)
    print(f"{len(probes)} probes, {len(bad)} disagreements")
    for line in bad:
        print("  " + line)
    if args.extract:
        enc = {v: {"zlib": True, "complevel": 9} for v in ("time", "mean_vx")}
        part = args.extract.with_name(args.extract.stem + ".part.nc")
        with replacing(args.extract, part) as tmp:
            to_dataset(probes).to_netcdf(tmp, encoding=enc)


if __name__ == "__main__":
    main()
