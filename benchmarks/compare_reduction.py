"""Scenes of a finished run re-reduced by this tree, compared with the run's own profiles.nc.

Each scene's run directory is copied from ``--results`` (never written there) to ``--out``;
the time series of the segments whose dumps are still there are deleted from the copy, so
that this tree computes them again (the pruned segments keep theirs: their dumps are gone);
:func:`granflow.run.reduction.reduce_run` then reduces the copy with the config's
``profiles.bin_width_over_d`` and the scene's config subset, as the ``reduce_profiles`` rule
does, and ``xarray.testing.assert_identical`` compares the result with the run's
``profiles.nc``. The attributes that say which code wrote a file, and when (``source``,
``history``, ``granflow_git_commit``, ``granflow_git_dirty``), are left out of the comparison.

    .venv/bin/python benchmarks/compare_reduction.py --results /work/base/results \\
        --config /work/base/config/config.yaml --out /tmp/rereduce [--scenes 4] [SCENE ...]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import xarray as xr

from granflow.model import config as gconfig
from granflow.model import sweep
from granflow.run.reduction import reduce_run
from granflow.run.rundir import segment_file

#: attributes naming the code that wrote a file and when: not what the file holds
VERSION_ATTRS = ("source", "history", "granflow_git_commit", "granflow_git_dirty")


def _without_version(ds: xr.Dataset) -> xr.Dataset:
    ds = ds.copy()
    for key in VERSION_ATTRS:
        ds.attrs.pop(key, None)
    return ds


def rereduce(results: Path, scene: str, out: Path, config: dict) -> xr.Dataset:
    """``scene``'s run copied under ``out`` and reduced there by this tree."""
    run = out / scene / "run"
    if run.exists():
        shutil.rmtree(run)
    shutil.copytree(results / "scenes" / scene / "run", run)
    manifest = json.loads((run / "manifest.json").read_text())
    for seg in manifest["segments"]:
        if seg.get("kept", "all") in ("all", "atoms"):
            (run / segment_file(seg["index"], "ts.nc")).unlink(missing_ok=True)
    return reduce_run(run / "manifest.json", out / scene / "profiles.nc",
                      bin_width_over_d=config["profiles"]["bin_width_over_d"],
                      config_subset=sweep.scene_config_subset(
                          config, scene.rsplit("/seed~", 1)[0]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", type=Path, required=True)
    ap.add_argument("--config", type=Path, required=True)
    ap.add_argument("--out", type=Path, default=Path("/tmp/granflow-rereduce"))
    ap.add_argument("--scenes", type=int, default=4, help="how many (when none is named)")
    ap.add_argument("scene", nargs="*")
    args = ap.parse_args(argv)
    config = gconfig.load(args.config)
    names = args.scene or [r.name for r in sweep.scene_runs(config, config)
                           if (args.results / "scenes" / r.name / "profiles.nc").exists()
                           ][:args.scenes]
    failed = 0
    for name in names:
        with xr.open_dataset(args.results / "scenes" / name / "profiles.nc") as base:
            base = base.load()
        mine = rereduce(args.results, name, args.out, config)
        with xr.open_dataset(args.out / name / "profiles.nc") as written:
            written = written.load()
        try:
            xr.testing.assert_identical(_without_version(written), _without_version(base))
            print(f"{name}: identical ({len(mine.data_vars)} variables, "
                  f"{mine.sizes.get('z', 0)} z bins)")
        except AssertionError as err:
            failed += 1
            print(f"{name}: DIFFERS\n{err}")
    print(f"{len(names) - failed} of {len(names)} scenes identical")
    return 1 if failed or not names else 0


if __name__ == "__main__":
    sys.exit(main())
