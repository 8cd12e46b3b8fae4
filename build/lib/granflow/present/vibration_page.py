"""The vibration regime's results page, printed from the stored data.

:func:`store` reduces the two studies of ``reference/vibration/study-{moving,still}.yaml``
to the small files kept in git (``reference/vibration/``): ``fits_per_seed.csv`` (every
law's value per bed and reading, from each study's ``fits.nc``), ``profiles.nc`` (the
vibrated scenes' scaled profiles, :func:`granflow.analysis.vibration_readings.reduce_sweep`)
and ``provenance.json``. :func:`page` prints the page's tables from those files only:
``granflow vibration page`` (``docs/explanation/vibration.md`` quotes its output).
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Mapping, Sequence

import xarray as xr

from granflow.analysis import vibration_readings as vr
from granflow.model import config as gconfig

__all__ = ["FITS_CSV", "PROFILES_NC", "PROVENANCE", "store", "page", "law_table",
           "fit_choice_table", "gamma_table"]

FITS_CSV, PROFILES_NC, PROVENANCE = "fits_per_seed.csv", "profiles.nc", "provenance.json"
_COLUMNS = ("reading", "seed", "label", "parameter", "condition", "value", "converged",
            "message")


def _commit() -> str:
    out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True, cwd=Path(__file__).resolve().parent)
    return out.stdout.strip() or "unknown"


def store(studies: Mapping[str, str | Path], out_dir: str | Path,
          configs: Mapping[str, str | Path]) -> list[Path]:
    """Write the stored data of the page from the two studies' result directories.

    Parameters
    ----------
    studies : mapping
        reading (``moving``, ``still``) -> the study's results directory
        (``results/study~NAME``, holding ``fits/fits.nc`` and ``sweep/sweep.nc``).
    out_dir : path
        Where the files go (``reference/vibration``).
    configs : mapping
        reading -> the config file the study ran with (its ``vibration.frequency`` is
        read; the path is recorded in ``provenance.json``).

    Returns
    -------
    list of Path
        The files written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    records: list[dict[str, Any]] = []
    reduced = []
    stamps, made = {}, {}
    for reading in vr.READINGS:
        root = Path(studies[reading])
        with xr.open_dataset(root / "fits" / "fits.nc") as fds:
            records += vr.per_seed_records(fds.load(), reading)
        sweep_path = root / "sweep" / "sweep.nc"
        with xr.open_dataset(sweep_path) as sw:
            freq = gconfig.load(configs[reading])["vibration"]["frequency"]
            reduced.append(vr.reduce_sweep(sw.load(), reading, freq))
            made[reading] = {"commit": str(sw.attrs.get("granflow_git_commit", "unknown")),
                             "dirty": str(sw.attrs.get("granflow_git_dirty", "unknown"))}
        stamps[reading] = datetime.fromtimestamp(sweep_path.stat().st_mtime,
                                                 timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    with open(out / FITS_CSV, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=_COLUMNS)
        w.writeheader()
        for r in records:
            w.writerow({**r, "value": "" if not math.isfinite(r["value"]) else
                        f"{r['value']:.8g}"})
    prof = xr.concat(reduced, dim="scene", combine_attrs="drop_conflicts")
    prof.attrs.pop("reading", None)
    enc = {v: {"zlib": True, "complevel": 6} for v in prof.data_vars}
    prof.to_netcdf(out / PROFILES_NC, encoding=enc)
    prov = {"commit": _commit(), "data_written": stamps, "simulated_by": made,
            "configs": {k: str(v) for k, v in configs.items()},
            "studies": {k: str(v) for k, v in studies.items()}}
    (out / PROVENANCE).write_text(json.dumps(prov, indent=2) + "\n")
    return [out / FITS_CSV, out / PROFILES_NC, out / PROVENANCE]


def _fmt(x: float, digits: int = 3) -> str:
    return f"{x:.{digits}g}" if math.isfinite(x) else ""


def _pm(stat: tuple[float, float, int]) -> str:
    mean, se, n = stat
    if n == 0:
        return "fit failed"
    return f"{_fmt(mean)} ± {_fmt(se, 2)} (n = {n})" if math.isfinite(se) else \
        f"{_fmt(mean)} (n = {n})"


def law_table(summaries: Sequence[vr.LawSummary]) -> str:
    """Markdown: per law, both readings' mean ± s.e. over beds and verdicts, the paper's
    value (only beside a reading whose fit did not fail everywhere) and still − moving."""
    head = ("| law | floor moving | verdict | floor still | verdict | paper | "
            "still − moving |")
    lines = [head, "|---|---|---|---|---|---|---|"]
    for s in summaries:
        d, e = s.difference
        any_ok = any(s.stats[r][2] for r in vr.READINGS)
        diff = f"{d:+.3g} ± {_fmt(e, 2)}" if math.isfinite(d) else ""
        if math.isfinite(d) and math.isfinite(e) and e > 0:
            diff += f" ({abs(d) / e:.1f}σ)"
        lines.append(f"| {s.label} | {_pm(s.stats['moving'])} | {s.verdicts['moving']} | "
                     f"{_pm(s.stats['still'])} | {s.verdicts['still']} | "
                     f"{_fmt(s.paper) if any_ok else ''} | {diff} |")
    failed = [f"{s.label}, {r}: {s.failures[r]}" for s in summaries for r in vr.READINGS
              if s.failures[r]]
    if failed:
        lines += ["", "Failed fits (left out of the mean): " + "; ".join(failed) + "."]
    return "\n".join(lines) + "\n"


def fit_choice_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Markdown: every fit choice's value per reading, then each law's baseline with the
    error its verdict uses (:func:`granflow.analysis.vibration_readings.choice_error`)."""
    lines = ["| law | choice | option | the paper's text | floor moving | floor still |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        mark = (" (baseline)" if r["baseline"] else "") + \
            ("" if r.get("systematic", True) else " (not in the systematic)")
        lines.append(f"| {r['law']} | {r['knob']} | {r['option']}{mark} | {r['paper']} | "
                     f"{_pm(r['moving'])} | {_pm(r['still'])} |")
    lines += ["", "| law | reading | baseline ± s.e. | ± choices (systematic) | total ± | "
              "paper | verdict | outside the band by |", "|---|---|---|---|---|---|---|---|"]
    for label, parameter, _ in vr.FIT_CHOICE_LAWS:
        for reading in vr.READINGS:
            c = vr.choice_error(rows, parameter, reading)
            ok = math.isfinite(c["mean"])
            lines.append(
                f"| {label} | {reading} | {_fmt(c['mean'])} ± {_fmt(c['se'], 2)} | "
                f"{_fmt(c['systematic'], 2)} | {_fmt(c['error'], 2)} | "
                f"{_fmt(c['paper']) if ok else ''} | {c['verdict']} | "
                f"{_fmt(c['sigma_out'], 2) + 'σ' if ok and math.isfinite(c['sigma_out']) else ''}"
                " |")
    return "\n".join(lines) + "\n"


def gamma_table(profiles: xr.Dataset, gamma: float = 2.13) -> str:
    """Markdown: the candidates for Eq. 12's γ under both readings (none fitted)."""
    lines = ["| candidate | floor moving | verdict | floor still | verdict | paper |",
             "|---|---|---|---|---|---|"]
    per = {r: vr.gamma_candidates(profiles, r, gamma) for r in vr.READINGS}
    for k, row in enumerate(per["moving"]):
        st = per["still"][k]
        cells = [f"{_fmt(r['value'][0])} (from Γ, f)" if r["computed"] else _pm(r["value"])
                 for r in (row, st)]
        lines.append(f"| {row['candidate']} | {cells[0]} | {row['verdict']} | "
                     f"{cells[1]} | {st['verdict']} | {_fmt(row['paper'])} |")
    return "\n".join(lines) + "\n"


def page(data_dir: str | Path) -> str:
    """The page's tables (Markdown) from the stored files of ``data_dir`` alone."""
    data = Path(data_dir)
    with open(data / FITS_CSV, newline="", encoding="utf-8") as fh:
        records = [{**r, "value": float(r["value"]) if r["value"] else math.nan}
                   for r in csv.DictReader(fh)]
    prov = json.loads((data / PROVENANCE).read_text())
    with xr.open_dataset(data / PROFILES_NC) as ds:
        profiles = ds.load()
    seeds = sorted({int(s) for s in profiles["seed"].values})
    dates = ", ".join(f"{k} {v}" for k, v in prov["data_written"].items())
    cfgs = ", ".join(f"`{c}`" for c in prov.get("configs", {}).values())
    sims = sorted({v["commit"][:7] for v in prov.get("simulated_by", {}).values()})
    sim = f"collected at commit {', '.join(f'`{c}`' for c in sims)}, " if sims else ""
    out = [f"Sweeps {sim}stored at `{prov['commit']}` with {cfgs} (seeds {seeds}), "
           f"written {dates}; printed by `granflow vibration page {data_dir}`.", "",
           "### The laws under both readings", "", law_table(vr.law_summaries(records)),
           "### What the fits depend on (ξ and Eq. 9)", "",
           fit_choice_table(vr.fit_choice_rows(profiles)),
           "### Eq. 12's γ: the normalisations (Γ = 2.13)", "", gamma_table(profiles)]
    return "\n".join(out)
