"""Provenance attributes and atomic writing of the datasets granflow produces."""

from __future__ import annotations

import functools
import json
import os
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Mapping

import xarray as xr

from granflow import __version__
from granflow.core.atomic import replacing

#: a scene run's N in its name (``theta~24/N~12500/gamma~0/...``: granflow.model.sweep)
_NAME_N = re.compile(r"(?:^|/)N~([0-9]+)(?=/|$)")


def n_of_name(name: str) -> int | None:
    """The N a scene run's name carries (``.../N~12500/...``: the config's, Table 2's N),
    None for a name without one (an h_stop probe, a phase chain)."""
    m = _NAME_N.search(str(name))
    return int(m.group(1)) if m else None


def attrs(manifest: Mapping[str, Any], config_subset: Mapping[str, Any] | None = None
          ) -> dict[str, Any]:
    """netCDF-safe provenance attributes of a dataset made from the run in ``manifest``.

    A scene run's ``N`` (the config's N, from its name: :func:`n_of_name`) and ``n_beads``
    (the flowing beads simulated on its smaller base) are attributes where the run has them.
    """
    counts: dict[str, int] = {}
    n = n_of_name(str(manifest.get("scene_name", "")))
    if n is not None:
        counts["N"] = n
    beads = manifest.get("scene", {}).get("n_particles")
    if beads is not None:
        counts["n_beads"] = int(beads)
    return {
        **counts,
        "granflow_version": __version__,
        "liggghts_version": str(manifest.get("liggghts_version", "unknown")),
        "seed": int(manifest.get("seed", 0)),
        "scene_name": str(manifest.get("scene_name", "")),
        "scene": json.dumps(manifest.get("scene", {}), sort_keys=True),
        "config": json.dumps(dict(config_subset or {}), sort_keys=True, default=str),
        "steady": int(bool(manifest.get("steady", False))),
        "steady_reason": str(manifest.get("verdict", {}).get("reason", "")),
        "simulated_time_s": float(manifest.get("simulated_time", 0.0)),
        "mpi_ranks": int(manifest.get("mpi_ranks", 1)),
        "bed_coverage": float(manifest.get("bed_coverage", float("nan"))),
    }


#: the CF version the global attributes follow (CF-1.10, section 2.6)
CONVENTIONS = "CF-1.10"
#: the paper every dataset reproduces
REFERENCES = ("Gaudel, N. and Kiesgen de Richter, S. (2019), Effect of vibrations on granular "
              "material flows down an inclined plane using DEM simulations, Powder Technology "
              "346, 256-264, doi:10.1016/j.powtec.2019.01.080")
#: titles of the datasets the pipeline writes, by file name
TITLES = {
    "profiles.nc": "granflow scene: time-averaged depth profiles of one DEM run",
    "sweep.nc": "granflow sweep: per-scene scalars and depth profiles",
    "fits.nc": "granflow fits of the paper's laws",
    "hstop.nc": "granflow h_stop: deposit heights from the h_stop chains",
    "convergence.nc": "granflow convergence: observables against numerical knobs",
}
_ROOT = Path(__file__).resolve().parents[3]


@functools.lru_cache(maxsize=1)
def git_state() -> tuple[str, bool]:
    """The project's git commit and whether its tracked files differ from it (dirty).

    ``("unknown", False)`` outside a git checkout.
    """
    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(_ROOT), *args], capture_output=True,
                              text=True, timeout=20).stdout.strip()
    try:
        commit = git("rev-parse", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        return "unknown", False
    return (commit or "unknown"), (dirty if commit else False)


def _command() -> str:
    """What is writing: the Snakemake rule (inside a script: directive) or the command line."""
    smk = getattr(sys.modules.get("__main__"), "snakemake", None)
    rule = getattr(smk, "rule", None)
    if rule:
        return f"snakemake rule {rule} (workflow/scripts)"
    return " ".join(shlex.quote(a) for a in [Path(sys.argv[0]).name, *sys.argv[1:]]) \
        if sys.argv and sys.argv[0] else "python"


def _title(ds: xr.Dataset, name: str) -> str:
    """The title of a dataset written as ``name``: the pipeline's own file kinds by name (a
    dataset merged from others must not keep theirs), else the dataset's own."""
    if name in TITLES:
        return TITLES[name]
    if name.startswith("seg") and name.endswith(".ts.nc"):
        return "granflow scene: time series of one run segment"
    return str(ds.attrs.get("title") or "granflow dataset")


#: units of the numeric global attributes granflow's datasets carry; CF gives global
#: attributes no units, so each is stated beside it as ``<name>_units``
ATTRIBUTE_UNITS = {"dt": "s", "z0": "m", "bin_width": "m", "d": "m", "density": "kg m-3",
                   "simulated_time_s": "s", "surface_depth_d": "1", "bulk_margin_d": "1"}
ATTRIBUTE_CONVENTION = ("a numeric global attribute <name> has its UDUNITS units in the "
                        "global attribute <name>_units")


def cf_attrs(ds: xr.Dataset, path: str | Path) -> None:
    """Lay the CF global attributes and the ``z`` axis attributes on ``ds`` (in place).

    Global attributes (CF-1.10 section 2.6.2): ``Conventions``, ``title`` (kept if set),
    ``institution``-free ``source`` (LIGGGHTS version, granflow version, git commit and a
    dirty flag), ``history`` (one line per write: UTC time and command, appended to any
    history the dataset already holds), ``references`` (the paper's DOI); plus
    ``granflow_version``, ``granflow_git_commit`` and ``granflow_git_dirty`` (0/1) as
    separate attributes. A vertical coordinate ``z`` gets ``positive = "up"`` and
    ``axis = "Z"`` (section 4.3), ``time`` is a CF time coordinate (:func:`time_axis`), a
    text dimension coordinate (scene names) is written as a char array (labels, CF 6.1:
    not a numeric coordinate variable), and no floating-point
    coordinate is written with a ``_FillValue``, no text variable with ``units``, no
    variable with a ``coordinates`` encoding naming variables it lacks (kept from a file it
    was read from: xarray writes the right one). A global
    attribute of
    :data:`ATTRIBUTE_UNITS` gets its units beside it (``dt_units = "s"`` ...;
    ``attribute_units`` states the convention).
    """
    commit, dirty = git_state()
    lig = str(ds.attrs.get("liggghts_version", "")) or "LIGGGHTS (version not recorded)"
    stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    line = f"{stamp}: {Path(path).name} written by {_command()}"
    old = str(ds.attrs.get("history", ""))
    ds.attrs.update({
        "Conventions": CONVENTIONS,
        "title": _title(ds, Path(path).name),
        "source": f"{lig}; granflow {__version__} (git {commit}{' dirty' if dirty else ''})",
        "history": f"{old}\n{line}" if old else line,
        "references": REFERENCES,
        "granflow_version": str(ds.attrs.get("granflow_version") or __version__),
        "granflow_git_commit": commit,
        "granflow_git_dirty": int(dirty),
    })
    if "z" in ds.variables:
        ds["z"].attrs.update(positive="up", axis="Z")
        ds["z"].attrs.setdefault("standard_name", "height")
    if "time" in ds.variables:
        time_axis(ds["time"])
    for name in ds.dims:  # a text coordinate variable as a char array (string labels)
        if name in ds.variables and ds[name].dtype.kind in "OSU":
            ds[name].encoding["dtype"] = "S1"
    units = {f"{k}_units": u for k, u in ATTRIBUTE_UNITS.items() if k in ds.attrs}
    if units:
        ds.attrs.update(units, attribute_units=ATTRIBUTE_CONVENTION)
    for name in ds.variables:  # units belong to numbers: text carries none (CF 3.1)
        if ds[name].dtype.kind in "OSU":
            ds[name].attrs.pop("units", None)
    for name in ds.coords:  # a coordinate has no missing values: no _FillValue (CF 2.5.1)
        if ds[name].dtype.kind == "f":
            ds[name].encoding["_FillValue"] = None
    for name in ds.variables:  # a variable read from another file, then renamed, keeps
        # that file's "coordinates": dropped when it names what this dataset lacks (CF 5)
        listed = str(ds[name].encoding.get("coordinates", "")).split()
        if any(c not in ds.variables for c in listed):
            del ds[name].encoding["coordinates"]


#: the epoch of a simulated time axis: nominal, it stands for the run's start (time 0)
TIME_EPOCH = "1970-01-01 00:00:00"
#: read a dataset with a simulated time axis with this, to keep time in seconds (floats)
READ_TIMES = {"decode_times": False}


def time_axis(time: xr.DataArray) -> None:
    """Make a simulated-seconds coordinate (units "s") a CF time coordinate, in place:
    ``units = "seconds since 1970-01-01 00:00:00"`` (CF 4.4), ``standard_name = "time"``,
    ``axis = "T"`` and a ``comment`` that says the epoch stands for the run's start (time 0,
    LIGGGHTS timestep 0), not a date. Read such a file with ``decode_times=False``
    (:data:`READ_TIMES`) to keep seconds."""
    if str(time.attrs.get("units", "s")) in ("s", "second", "seconds"):
        time.attrs["units"] = f"seconds since {TIME_EPOCH}"
    time.attrs.update(standard_name="time", axis="T", calendar="proleptic_gregorian")
    time.attrs.setdefault("comment", f"simulated time in seconds since the run's start "
                          f"(time 0 = LIGGGHTS timestep 0); the epoch {TIME_EPOCH} is "
                          "nominal and stands for that start, not a date")


def text_labels(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with the text dimension coordinates a char array gave back as objects made
    ``str`` again (what they were before :func:`write_dataset`)."""
    text = {n: ds[n].astype(str) for n in ds.dims if n in ds.variables
            and ds[n].dtype == object}
    return ds.assign_coords(text) if text else ds


def write_dataset(ds: xr.Dataset, path: str | Path) -> None:
    """Write ``ds`` to netCDF atomically (:func:`granflow.core.atomic.replacing`).

    The CF global attributes are laid on a copy first (:func:`cf_attrs`).
    """
    path = Path(path)
    ds = ds.copy()
    try:
        cf_attrs(ds, path)
    except Exception as err:  # noqa: BLE001 - provenance never costs a run its dataset
        ds.attrs["Conventions"] = CONVENTIONS
        ds.attrs["history"] = f"CF attributes incomplete: {type(err).__name__}: {err}"
    with replacing(path) as tmp:
        try:
            ds.to_netcdf(tmp)
        except Exception as err:
            st = os.statvfs(path.parent)  # before the .part is deleted and frees its space
            free = st.f_bavail * st.f_frsize
            cause = f"the disk is full ({free} bytes free)" if free < 1 << 20 else \
                (str(err).strip() or type(err).__name__)
            raise OSError(f"cannot write {path}: {cause}") from err
