"""Provenance attributes and atomic writing of the datasets granflow produces."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Mapping

import xarray as xr

from granflow import __version__


def attrs(manifest: Mapping[str, Any], config_subset: Mapping[str, Any] | None = None
          ) -> dict[str, Any]:
    """netCDF-safe provenance attributes of a dataset made from the run in ``manifest``."""
    return {
        "granflow_version": __version__,
        "liggghts_version": str(manifest.get("liggghts_version", "unknown")),
        "seed": int(manifest.get("seed", 0)),
        "scene_name": str(manifest.get("scene_name", "")),
        "scene": json.dumps(manifest.get("scene", {}), sort_keys=True),
        "config": json.dumps(config_subset or {}, sort_keys=True),
        "steady": int(bool(manifest.get("steady", False))),
        "steady_reason": str(manifest.get("verdict", {}).get("reason", "")),
        "simulated_time_s": float(manifest.get("simulated_time", 0.0)),
        "mpi_ranks": int(manifest.get("mpi_ranks", 1)),
        "bed_coverage": float(manifest.get("bed_coverage", float("nan"))),
    }


def write_dataset(ds: xr.Dataset, path: str | Path) -> None:
    """Write ``ds`` to netCDF under a temporary name, then rename it into place."""
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"cannot write {path}: it is a directory")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    try:
        ds.to_netcdf(tmp)
        os.replace(tmp, path)
    except Exception as err:
        st = os.statvfs(path.parent)  # before the .part is deleted and frees its space
        free = st.f_bavail * st.f_frsize
        tmp.unlink(missing_ok=True)  # no half-written file is left behind
        cause = f"the disk is full ({free} bytes free)" if free < 1 << 20 else \
            (str(err).strip() or type(err).__name__)
        raise OSError(f"cannot write {path}: {cause}") from err
