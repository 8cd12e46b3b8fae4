"""The fidelity ladder: the paper's laws fitted at named rungs, against each rung's cost.

A rung is a preset (``config/presets/<rung>.yaml``, pickable as ``fidelity: <rung>``):
the quick preset, a base of 4 times its area, the paper's 20d x 100d base for the h_stop
laws, and one-knob rungs that change one numerical knob of quick (the h_stop probe's
observation time, dt, the averaging time, the bed's coverage reading). :data:`RUNGS` lists
them with the knobs they change against quick (a test holds the presets to it) and the bed
seeds each is run with.

Every (rung, seed) is its own study, a nested Snakemake run of the whole workflow in
``RESULTS/ladder/<rung>/seed~<K>/`` (:func:`study_command`), so rungs never overwrite each
other or the reproduction. Its fits are read as ``fits.nc`` is today (one seed) and as the
helpers' contract has it (a ``seed`` dimension with ``value_per_seed``)
(:func:`read_fits`); its cost is the CPU time its jobs' Snakemake benchmark files measured
(:func:`measured_cost`). :func:`ladder_dataset` gathers them on the dimensions ``rung``,
``law`` and ``seed``: per rung and law the mean over seeds, the standard error over
realizations, the fits' own standard error, and a verdict (:func:`verdicts`).
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import xarray as xr

from granflow import __version__
from granflow.analysis import sweep_fits
from granflow.core.atomic import atomic_write_text
from granflow.model import config as gconfig
from granflow.model import cost as gcost

#: the rung every other is compared with
BASE = "quick"


@dataclass(frozen=True)
class Rung:
    """One rung: its preset, what it changes against quick, which laws it fits.

    ``changes`` maps dotted preset keys (``hstop.window``) to their values in the rung's
    preset, against ``config/presets/quick.yaml``. ``parts`` is ``all`` (the scenes and the
    h_stop chains: every law) or ``hstop`` (the chains only: Eq. 1 and Gamma_c).
    """

    name: str
    knob: str
    changes: Mapping[str, Any] = field(default_factory=dict)
    parts: str = "all"
    seeds: tuple[int, ...] = (1, 2)

    def __post_init__(self) -> None:
        if self.parts not in ("all", "hstop"):
            raise ValueError(f"rung {self.name}: parts = {self.parts!r}, allowed 'all', "
                             "'hstop'")
        if not self.seeds or any(int(s) < 1 for s in self.seeds):
            raise ValueError(f"rung {self.name}: seeds = {self.seeds!r}, positive integers")


RUNGS: tuple[Rung, ...] = (
    Rung(BASE, "the quick preset (10d x 10d base)", {}, "all", (1, 2, 3)),
    Rung("quick-base20x20", "base 20d x 20d (4 x the area), h_stop chains of Eq. 1 only",
         {"box.lx_over_d": 20, "box.ly_over_d": 20, "parallel.max_ranks": 4,
          **{f"hstop.rows.{row}.{key}": None
             for row in ("gammac", "phase10d") for key in ("theta", "gamma")}},
         "all", (1, 2)),
    Rung("hstop-base20x100", "the paper's base 20d x 100d, h_stop chains only",
         {"box.lx_over_d": 20, "box.ly_over_d": 100, "parallel.max_ranks": 16, "rows": {}},
         "hstop", (1,)),
    Rung("quick-window3x", "the earlier bisection protocol with its window 1.47 s, "
         "probe_time 14.7 s (3 x quick's old ones)",
         {"hstop.protocol": "bisection", "hstop.max_probes": 8, "hstop.window": 1.47,
          "hstop.probe_time": 14.7}, "all", (1, 2)),
    Rung("quick-dt-half", "dt 5e-5 s (quick / 2)", {"timing.dt": 5.0e-5}, "all", (1, 2)),
    Rung("quick-average2x", "average_time 1.96 s (2 x quick)", {"timing.average_time": 1.96},
         "all", (1, 2)),
    Rung("quick-bed-volume", "bed.coverage read as a volume fraction (area 0.675, settled)",
         {"bed.coverage_reading": "volume"}, "all", (1, 2)),
)


def rung(name: str) -> Rung:
    """The rung named ``name``; ValueError naming the allowed ones otherwise."""
    for r in RUNGS:
        if r.name == name:
            return r
    raise ValueError(f"ladder rung {name!r}: no such rung; allowed: {[r.name for r in RUNGS]}")


def flatten(mapping: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Dotted keys of a nested mapping (``{"a": {"b": 1}}`` -> ``{"a.b": 1}``); an empty
    mapping stays a value."""
    out: dict[str, Any] = {}
    for key, value in mapping.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            out.update(flatten(value, dotted + "."))
        else:
            out[dotted] = value
    return out


#: preset sections that are studies of their own, not knobs of a rung (a rung preset leaves
#: them out: the phase diagram is priced and run by ``snakemake phase``)
NOT_RUNG_SECTIONS = ("phase",)


def preset_changes(base: Mapping[str, Any], preset: Mapping[str, Any]) -> dict[str, Any]:
    """The dotted keys whose value differs between two presets, with ``preset``'s value
    (a key ``preset`` drops is given as None), outside :data:`NOT_RUNG_SECTIONS`. A key of
    ``base`` whose mapping ``preset`` replaces by an empty one (``rows: {}``) is reported
    once, as that key."""
    def rung_part(p: Mapping[str, Any]) -> dict[str, Any]:
        return {k: v for k, v in p.items() if k not in NOT_RUNG_SECTIONS}

    fb, fp = flatten(rung_part(base)), flatten(rung_part(preset))
    out: dict[str, Any] = {k: v for k, v in fp.items() if fb.get(k, object()) != v}
    emptied = [k for k, v in fp.items() if v == {}]
    for key in [k for k in fb if k not in fp]:
        if not any(key.startswith(e + ".") for e in emptied):
            out[key] = None
    return out


# ---- the nested study of one (rung, seed) --------------------------------------------------
def study_dir(root: str | Path, rung_name: str, seed: int) -> Path:
    """The directory of one (rung, seed) study: ``<root>/<rung>/seed~<K>``."""
    return Path(root) / rung_name / f"seed~{int(seed)}"


def study_targets(r: Rung) -> list[str]:
    """What the nested run builds (relative to its directory): the fits for a full rung,
    the h_stop dataset for an h_stop rung (a sweep without scenes cannot be collected;
    :func:`fit_hstop_only` fits it)."""
    if r.parts == "hstop":
        return ["results/hstop/hstop.nc"]
    return ["results/tables/fits.csv", "results/fits/fits.nc"]


def study_command(r: Rung, seed: int, *, snakemake: Sequence[str], snakefile: str | Path,
                  configfiles: Sequence[str | Path], workdir: str | Path,
                  cores: int) -> list[str]:
    """The nested Snakemake run of one (rung, seed): the project's workflow with
    ``fidelity`` and the one realization ``seeds=[K]`` (:func:`granflow.model.sweep.seeds`
    reads it), in its own working directory ``workdir``."""
    return [*map(str, snakemake), "--snakefile", str(snakefile), "--directory", str(workdir),
            "--configfile", *map(str, configfiles), "--cores", str(int(cores)),
            "--config", f"fidelity={r.name}", f"seeds=[{int(seed)}]", "--",
            *study_targets(r)]


def selected(names: Sequence[str], seeds: Sequence[int] | None = None,
             rung_seeds: Mapping[str, Sequence[int]] | None = None) -> list[Rung]:
    """The rungs of ``ladder.rungs``, in :data:`RUNGS` order, each with the seeds of
    ``ladder.rung_seeds`` for it, else ``ladder.seeds`` when given, else its own."""
    for name in [*names, *(rung_seeds or {})]:
        rung(name)
    out = []
    for r in (r for r in RUNGS if r.name in names):
        chosen = (rung_seeds or {}).get(r.name) or seeds
        out.append(replace(r, seeds=tuple(int(s) for s in chosen)) if chosen else r)
    return out


def fit_hstop_only(hstop: xr.Dataset) -> xr.Dataset:
    """The fits of an h_stop rung (no scene): the analysis on its h_stop dataset alone;
    the laws that need scenes come out failed ("no scene in the sweep")."""
    return sweep_fits.analysis_dataset(None, hstop, attrs={"ladder": "h_stop chains only"})


def priced(r: Rung, config_file: str | Path) -> dict[str, float]:
    """``granflow estimate`` of one seed of the rung: core-hours, upper and lower bound (the
    config's own ``seeds`` replaced by one, as each of the rung's studies runs one)."""
    cfg = gconfig.load(config_file, overrides={"fidelity": r.name, "seeds": [1]})
    return {bound: gcost.estimate(cfg, bound).core_seconds / 3600.0 for bound in gcost.BOUNDS}


def measured_cost(benchmark_dir: str | Path,
                  runs_dir: str | Path | None = None) -> dict[str, float]:
    """The cost a study measured: its Snakemake benchmark files (``*.tsv``, every job) and,
    with ``runs_dir``, the manifests of its LIGGGHTS runs (``**/manifest.json``).

    ``core_hours`` is the CPU time the benchmark files record (column ``cpu_time``, s).
    Snakemake samples it every few seconds per process and keeps each process's last
    sample, so a job made of short LIGGGHTS starts (segments, probes) is undercounted.
    ``job_hours`` is the jobs' summed wall time (column ``s``), which on a shared machine
    counts the waiting too. ``n_jobs`` files. With ``runs_dir``: ``run_core_hours``, the
    MPI ranks x wall seconds of every run (the cores the runs held: their CPU time on an
    idle machine, more on a shared one), ``particle_steps``, their work whatever the
    machine, and ``n_runs``. A benchmark file without those columns is refused, naming it.
    """
    cpu = wall = 0.0
    n = 0
    for path in sorted(Path(benchmark_dir).rglob("*.tsv")):
        rows = list(csv.DictReader(io.StringIO(path.read_text()), delimiter="\t"))
        if not rows or "s" not in rows[0] or "cpu_time" not in rows[0]:
            raise ValueError(f"{path}: not a Snakemake benchmark file (columns s and "
                             "cpu_time wanted)")
        for row in rows:
            cpu += _number(row["cpu_time"])
            wall += _number(row["s"])
        n += 1
    out = {"core_hours": cpu / 3600.0, "job_hours": wall / 3600.0, "n_jobs": float(n)}
    if runs_dir is not None:
        out.update(run_cost(runs_dir))
    return out


def run_cost(runs_dir: str | Path) -> dict[str, float]:
    """``run_core_hours`` (ranks x wall), ``particle_steps`` and ``n_runs`` summed over the
    run manifests under ``runs_dir`` that record them."""
    held = steps = 0.0
    n = 0
    for path in sorted(Path(runs_dir).rglob("manifest.json")):
        m = json.loads(path.read_text())
        if not all(k in m for k in ("mpi_ranks", "wall_seconds", "particle_steps")):
            continue
        held += float(m["mpi_ranks"]) * float(m["wall_seconds"])
        steps += float(m["particle_steps"])
        n += 1
    return {"run_core_hours": held / 3600.0, "particle_steps": steps, "n_runs": float(n)}


def _number(text: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        return 0.0  # Snakemake writes NA for a job too short to be sampled
    return value if math.isfinite(value) else 0.0


# ---- reading one study's fits -------------------------------------------------------------
def law_key(parameter: str, condition: str) -> str:
    """One law of the ladder: a fitted parameter under its condition."""
    return f"{parameter} [{condition}]" if condition else parameter


def read_fits(ds: xr.Dataset, seed: int) -> dict[str, dict[str, Any]]:
    """Per law (:func:`law_key`) of one study's fits Dataset: per-seed values and the rest.

    ``fits.nc`` as it is today (``value``/``std`` on ``fit`` x ``parameter``: one
    realization, seed ``seed``) and as the helpers' contract has it (a ``seed`` dimension
    with ``value_per_seed(fit, parameter, seed)`` and ``fit_stderr``). A parameter belongs
    to a fit where ``order >= 0`` (or, without ``order``, where the fit has a value or a
    paper value). Returns ``{law: {"parameter", "condition", "units", "values": {seed:
    value}, "fit_stderr", "paper_value", "band_low", "band_high", "status"}}`` (NaN where
    a number is missing), laws in the file's order.
    """
    contract = "seed" in ds.dims and "value_per_seed" in ds
    seeds = [int(s) for s in np.atleast_1d(ds["seed"].values)] if contract else [int(seed)]
    units = (ds["units"].values if "units" in ds.coords else
             np.full(ds.sizes["parameter"], "", dtype=str))
    out: dict[str, dict[str, Any]] = {}
    for i in range(ds.sizes["fit"]):
        cond = str(ds["condition"].values[i]) if "condition" in ds else ""
        status = str(ds["status"].values[i]) if "status" in ds else ""
        for j, par in enumerate(ds["parameter"].values):
            par = str(par)
            if not _belongs(ds, i, j):
                continue
            key = law_key(par, cond)
            if key in out:
                continue
            if contract:
                per = ds["value_per_seed"].isel(fit=i, parameter=j).values
                values = {s: float(v) for s, v in zip(seeds, np.atleast_1d(per))}
            else:
                values = {seeds[0]: _at(ds, "value", i, j)}
            fit_se = _at(ds, "fit_stderr", i, j) if "fit_stderr" in ds else _at(ds, "std", i, j)
            out[key] = {"parameter": par, "condition": cond, "units": str(units[j]),
                        "values": values, "fit_stderr": fit_se,
                        "paper_value": _at(ds, "paper_value", i, j),
                        "band_low": _at(ds, "band_low", i, j),
                        "band_high": _at(ds, "band_high", i, j), "status": status}
    return out


def _at(ds: xr.Dataset, var: str, i: int, j: int) -> float:
    if var not in ds:
        return math.nan
    v = ds[var]
    sel = {}
    if "fit" in v.dims:
        sel["fit"] = i
    if "parameter" in v.dims:
        sel["parameter"] = j
    value = v.isel(sel)
    if "seed" in value.dims:
        value = value.mean("seed")
    try:
        return float(value.values)
    except (TypeError, ValueError):
        return math.nan


def _belongs(ds: xr.Dataset, i: int, j: int) -> bool:
    if "order" in ds:
        return int(ds["order"].values[i, j]) >= 0
    return math.isfinite(_at(ds, "value", i, j)) or math.isfinite(_at(ds, "paper_value", i, j))


def merge_studies(studies: Iterable[Mapping[str, dict[str, Any]]]) -> dict[str, dict[str, Any]]:
    """The laws of several studies of one rung (one per seed), their per-seed values
    merged; the first study's texts and paper values kept."""
    out: dict[str, dict[str, Any]] = {}
    for laws in studies:
        for key, law in laws.items():
            if key not in out:
                out[key] = {**law, "values": dict(law["values"]),
                            "fit_stderrs": [law["fit_stderr"]]}
            else:
                out[key]["values"].update(law["values"])
                out[key]["fit_stderrs"].append(law["fit_stderr"])
    for law in out.values():
        finite = [x for x in law.pop("fit_stderrs") if math.isfinite(x)]
        law["fit_stderr"] = float(np.mean(finite)) if finite else math.nan
    return out


def combine(values: Sequence[float]) -> tuple[float, float, float, int]:
    """(mean, standard deviation, standard error, n) of the finite ``values`` over
    realizations: std with ddof 1, stderr = std / sqrt(n); NaN std and stderr with fewer
    than 2, everything NaN with none."""
    x = np.asarray([v for v in values if math.isfinite(v)], float)
    n = int(x.size)
    if n == 0:
        return math.nan, math.nan, math.nan, 0
    if n == 1:
        return float(x[0]), math.nan, math.nan, 1
    sd = float(x.std(ddof=1))
    return float(x.mean()), sd, sd / math.sqrt(n), n


# ---- the ladder dataset --------------------------------------------------------------------
def _rung_total(per_seed: np.ndarray) -> np.ndarray:
    """Per rung, the sum over its seeds of a (rung, seed) array; NaN where no seed has one."""
    return np.where(np.isfinite(per_seed).any(axis=-1), np.nansum(per_seed, axis=-1), np.nan)


def ladder_dataset(rungs: Mapping[str, Mapping[str, dict[str, Any]]],
                   costs: Mapping[str, Mapping[int, Mapping[str, float]]],
                   knobs: Mapping[str, str] | None = None,
                   priced: Mapping[str, Mapping[str, float]] | None = None) -> xr.Dataset:
    """Every rung's laws on dimensions ``rung`` x ``law`` x ``seed`` (CF attributes).

    ``rungs`` maps a rung name to its merged laws (:func:`merge_studies`); ``costs`` maps it
    to ``{seed: measured_cost(...)}``; ``knobs`` to its description; ``priced`` to the
    ``granflow estimate`` core-hours (``{"upper": h, "lower": h}``) of one seed.
    """
    names = list(rungs)
    laws, info = _laws_of(rungs)
    seeds = sorted({int(s) for r in names for law in rungs[r].values() for s in law["values"]}
                   | {int(s) for r in names for s in costs.get(r, {})})
    value, status, mean, sd, se, fit_se, n_real = _law_arrays(rungs, laws, seeds)
    per = "units per law: the law's units coordinate (degree, or 1)"
    ds = xr.Dataset(
        {
            "value_per_seed": (("rung", "law", "seed"), value,
                               {"long_name": "fitted value of one realization (bed seed)",
                                "comment": per}),
            "value": (("rung", "law"), mean, {"long_name": "mean over realizations",
                                              "comment": per}),
            "spread": (("rung", "law"), sd, {"long_name": "standard deviation over "
                                                          "realizations (ddof 1)",
                                             "comment": per}),
            "stderr": (("rung", "law"), se, {"long_name": "standard error over realizations, "
                                                          "std / sqrt(n) (NaN with one)",
                                             "comment": per}),
            "fit_stderr": (("rung", "law"), fit_se,
                           {"long_name": "the fits' own standard error, mean over seeds",
                            "comment": per}),
            "n_realizations": (("rung", "law"), n_real,
                               {"long_name": "realizations with a finite value",
                                "units": "1"}),
            "status": (("rung", "law", "seed"), status.astype(str),
                       {"long_name": "the fit's status in that study ('' if not run)"}),
            "paper_value": (("law",), np.array([info[k]["paper_value"] for k in laws]),
                            {"long_name": "value the paper reports", "comment": per}),
            "band_low": (("law",), np.array([info[k]["band_low"] for k in laws]),
                         {"long_name": "lower limit of the 'in band' range", "comment": per}),
            "band_high": (("law",), np.array([info[k]["band_high"] for k in laws]),
                          {"long_name": "upper limit of the 'in band' range",
                           "comment": per}),
            **_cost_variables(costs, names, seeds),
        },
        coords={
            "rung": ("rung", np.array(names, dtype=str), {"long_name": "ladder rung (preset)"}),
            "law": ("law", np.array(laws, dtype=str),
                    {"long_name": "fitted parameter [condition]"}),
            "seed": ("seed", np.array(seeds, dtype=np.int64),
                     {"long_name": "bed and pack seed of the realization", "units": "1"}),
            "parameter": ("law", np.array([info[k]["parameter"] for k in laws], dtype=str),
                          {"long_name": "fitted parameter"}),
            "condition": ("law", np.array([info[k]["condition"] for k in laws], dtype=str),
                          {"long_name": "conditions of the fit"}),
            "units": ("law", np.array([info[k]["units"] for k in laws], dtype=str),
                      {"long_name": "UDUNITS units of the law's values"}),
            "knob": ("rung", np.array([(knobs or {}).get(r, "") for r in names], dtype=str),
                     {"long_name": "what the rung changes against quick"}),
        },
        attrs={"title": "granflow fidelity ladder: the paper's laws at each rung",
               "granflow_version": __version__, "base_rung": BASE},
    )
    if priced:
        for bound in ("upper", "lower"):
            ds[f"priced_core_hours_{bound}"] = (
                ("rung",), np.array([priced.get(r, {}).get(bound, np.nan) for r in names]),
                {"long_name": f"granflow estimate of one seed ({bound} bound)", "units": "h"})
    verdict = verdicts(ds)
    ds["verdict"] = (("law",), np.array([verdict.get(k, "") for k in laws], dtype=str),
                     {"long_name": "converged / moving with <rungs> / not resolved by "
                                   "<rungs> / set by the model or protocol (out of band at "
                                   "every rung) / quick only"})
    return ds




def _laws_of(rungs: Mapping[str, Mapping[str, dict[str, Any]]]
             ) -> tuple[list[str], dict[str, dict[str, Any]]]:
    """The laws of every rung in the order met, and per law its texts and paper values
    (the first rung's, a missing paper value or band taken from a later rung)."""
    laws: list[str] = []
    info: dict[str, dict[str, Any]] = {}
    for r in rungs:
        for key, law in rungs[r].items():
            if key not in info:
                laws.append(key)
                info[key] = law
            for k in ("paper_value", "band_low", "band_high"):
                if not math.isfinite(info[key][k]) and math.isfinite(law[k]):
                    info[key] = {**info[key], k: law[k]}
    return laws, info


def _law_arrays(rungs: Mapping[str, Mapping[str, dict[str, Any]]], laws: Sequence[str],
                seeds: Sequence[int]) -> tuple[np.ndarray, ...]:
    """(rung, law, seed) values and statuses, and per (rung, law) the mean, spread, standard
    error and fit standard error over the realizations and their number (:func:`combine`)."""
    shape = (len(rungs), len(laws))
    value = np.full(shape + (len(seeds),), np.nan)
    status = np.full(shape + (len(seeds),), "", dtype=object)
    mean, sd, se, fit_se = (np.full(shape, np.nan) for _ in range(4))
    n_real = np.zeros(shape, dtype=np.int64)
    for a, r in enumerate(rungs):
        for b, key in enumerate(laws):
            law = rungs[r].get(key)
            if law is None:
                continue
            for s, v in law["values"].items():
                value[a, b, seeds.index(int(s))] = v
                status[a, b, seeds.index(int(s))] = law["status"]
            mean[a, b], sd[a, b], se[a, b], n_real[a, b] = combine(list(law["values"].values()))
            fit_se[a, b] = law["fit_stderr"]
    return value, status, mean, sd, se, fit_se, n_real


def _cost_variables(costs: Mapping[str, Mapping[int, Mapping[str, float]]],
                    names: Sequence[str], seeds: Sequence[int]) -> dict[str, Any]:
    """The measured costs of every (rung, seed) and their sums per rung."""
    core, job, held, steps = (np.full((len(names), len(seeds)), np.nan) for _ in range(4))
    for a, r in enumerate(names):
        for s, c in costs.get(r, {}).items():
            i = seeds.index(int(s))
            core[a, i], job[a, i] = c["core_hours"], c["job_hours"]
            held[a, i] = c.get("run_core_hours", np.nan)
            steps[a, i] = c.get("particle_steps", np.nan)
    return {
        "core_hours_per_seed": (("rung", "seed"), core,
                                {"long_name": "measured CPU time of the study's jobs "
                                              "(Snakemake benchmark cpu_time)",
                                 "units": "h"}),
        "job_hours_per_seed": (("rung", "seed"), job,
                               {"long_name": "summed wall time of the study's jobs",
                                "units": "h"}),
        "core_hours": (("rung",), _rung_total(core),
                       {"long_name": "measured CPU time of the rung, all its seeds",
                        "units": "h"}),
        "run_core_hours_per_seed": (("rung", "seed"), held,
                                    {"long_name": "MPI ranks x wall time of the study's "
                                                  "LIGGGHTS runs (run manifests)",
                                     "units": "h"}),
        "run_core_hours": (("rung",), _rung_total(held),
                           {"long_name": "MPI ranks x wall time of the rung's LIGGGHTS "
                                         "runs, all its seeds", "units": "h"}),
        "particle_steps_per_seed": (("rung", "seed"), steps,
                                    {"long_name": "particle-steps integrated by the "
                                                  "study's LIGGGHTS runs", "units": "1"}),
    }


def _scale(ds: xr.Dataset, a: int, b: int) -> float:
    """The spread a difference at rung ``a`` is judged against: the realization std where
    there are two, else the fit's own standard error."""
    sd = float(ds["spread"].values[a, b])
    return sd if math.isfinite(sd) else float(ds["fit_stderr"].values[a, b])


def verdicts(ds: xr.Dataset) -> dict[str, str]:
    """Per law: how it behaves on the ladder, against the base rung (quick).

    A rung *moves* a law when its mean differs from quick's by more than the larger of the
    two spreads (:func:`_scale`) and by at least twice the rung's own. Then the law is
    ``moving with <rungs> (quick -> value)``. A rung that does not move it but whose own
    spread is larger than quick's cannot tell a move from none: ``not resolved by <rungs>``.
    Otherwise ``set by the model or protocol`` when every measured rung is out of the band,
    else ``converged``. ``quick only`` when no other rung has a value, ``not measured`` when
    quick has none; ``no spread known ...`` when neither rung has a spread over seeds nor a
    fit standard error to judge the difference by.
    """
    out: dict[str, str] = {}
    names = [str(r) for r in ds["rung"].values]
    if BASE not in names:
        return out
    q = names.index(BASE)
    for b, key in enumerate(ds["law"].values):
        key = str(key)
        base = float(ds["value"].values[q, b])
        if not math.isfinite(base):
            out[key] = "not measured"
            continue
        others = [a for a in range(len(names))
                  if a != q and math.isfinite(float(ds["value"].values[a, b]))]
        if not others:
            out[key] = "quick only"
            continue
        moving, unresolved, unknown = [], [], []
        for a in others:
            own, ref = _scale(ds, a, b), _scale(ds, q, b)
            scales = [x for x in (ref, own) if math.isfinite(x)]
            diff = float(ds["value"].values[a, b]) - base
            if not scales:
                unknown.append(names[a])
            elif abs(diff) > max(scales) and not abs(diff) < 2 * own:
                moving.append(f"{names[a]} ({base:.3g} -> {float(ds['value'].values[a, b]):.3g})")
            elif math.isfinite(own) and math.isfinite(ref) and own > ref:
                unresolved.append(f"{names[a]} (±{own:.2g} against quick's ±{ref:.2g})")
        lo, hi = float(ds["band_low"].values[b]), float(ds["band_high"].values[b])
        measured = [q, *others]
        if moving:
            out[key] = "moving with " + ", ".join(moving)
        elif unresolved:
            out[key] = "not resolved by " + ", ".join(unresolved)
        elif unknown:
            out[key] = "no spread known to judge " + ", ".join(unknown) + " by"
        elif math.isfinite(lo) and math.isfinite(hi) and all(
                not lo <= float(ds["value"].values[a, b]) <= hi for a in measured):
            out[key] = "set by the model or protocol"
        else:
            out[key] = "converged"
    return out


COLUMNS = ("rung", "knob", "parameter", "condition", "units", "value", "stderr_realizations",
           "spread", "fit_stderr", "n_realizations", "values_per_seed", "paper_value",
           "band_low", "band_high", "core_hours", "run_core_hours", "particle_steps",
           "priced_core_hours_upper", "verdict")


def _fmt(x: Any) -> str:
    if isinstance(x, (float, np.floating)):
        return "" if not math.isfinite(float(x)) else f"{float(x):.6g}"
    return str(x)


def table_rows(ds: xr.Dataset) -> list[dict[str, str]]:
    """One row per (rung, law) with a value or a status: ladder.csv."""
    rows = []
    seeds = [int(s) for s in ds["seed"].values]
    for a, r in enumerate(ds["rung"].values):
        for b, key in enumerate(ds["law"].values):
            per = ds["value_per_seed"].values[a, b]
            if not np.isfinite(per).any() and not any(ds["status"].values[a, b]):
                continue
            priced = (ds["priced_core_hours_upper"].values[a]
                      if "priced_core_hours_upper" in ds else math.nan)
            rows.append({
                "rung": str(r), "knob": str(ds["knob"].values[a]),
                "parameter": str(ds["parameter"].values[b]),
                "condition": str(ds["condition"].values[b]),
                "units": str(ds["units"].values[b]), "value": _fmt(ds["value"].values[a, b]),
                "stderr_realizations": _fmt(ds["stderr"].values[a, b]),
                "spread": _fmt(ds["spread"].values[a, b]),
                "fit_stderr": _fmt(ds["fit_stderr"].values[a, b]),
                "n_realizations": str(int(ds["n_realizations"].values[a, b])),
                "values_per_seed": " ".join(f"{s}:{_fmt(v)}" for s, v in zip(seeds, per)
                                            if math.isfinite(v)),
                "paper_value": _fmt(ds["paper_value"].values[b]),
                "band_low": _fmt(ds["band_low"].values[b]),
                "band_high": _fmt(ds["band_high"].values[b]),
                "core_hours": _fmt(ds["core_hours"].values[a]),
                "run_core_hours": _fmt(ds["run_core_hours"].values[a]),
                "particle_steps": _fmt(float(_rung_total(ds["particle_steps_per_seed"].values[a]))),
                "priced_core_hours_upper": _fmt(priced),
                "verdict": str(ds["verdict"].values[b]),
            })
    return rows


def write_csv(ds: xr.Dataset, path: str | Path) -> Path:
    """ladder.csv, atomically."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(table_rows(ds))
    atomic_write_text(path, buf.getvalue())
    return Path(path)


def cost_json(cost: Mapping[str, float]) -> str:
    """A study's measured cost as the JSON the ladder rule writes beside its fits."""
    return json.dumps({k: float(v) for k, v in cost.items()}, indent=1, sort_keys=True)
