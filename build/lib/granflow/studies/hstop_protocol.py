"""The h_stop protocol against its knobs: the tables of docs/explanation/hstop.md.

Rows are JSON lines, one per step-down chain (``benchmarks/hstop_protocol.py`` writes them:
theta, seed, ``observation_time``, ``step_over_d``, the chain's summary of
:func:`granflow.run.hstop_chain.summary` without its probes, and ``entry_bead_seconds``,
the cost of the entry state every branch of one (theta, seed) shares). ``granflow
hstop-tables ROWS`` prints :func:`tables` (with the probes of ``probes.jsonl`` beside ROWS); with ``--hstop FILE`` (an ``hstop.nc`` of
several beds) also :func:`eq1_table`, Eq. 1 at Γ = 0 per bed on both heights.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import xarray as xr

from granflow.analysis import applicable, laws
from granflow.analysis.headline import headline_records
from granflow.analysis.sweep_fits import flow_rule_fits
from granflow.core import files
from granflow.core.paper_values import lookup

Row = Mapping[str, Any]
#: Eq. 1's parameters, in the paper's order
EQ1 = ("theta1_deg", "theta2_deg", "L")


def read_rows(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a JSON-lines file; a chain written twice (resumed) counts once, as its
    last line."""
    path = files.require_readable(Path(path))
    out: dict[tuple, dict[str, Any]] = {}
    for k, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
            key = (str(row.get("variant", "default")), float(row["theta"]),
                   float(row["gamma"]), int(row["seed"]), str(row.get("prep", "cut")),
                   float(row["observation_time"]), float(row["step_over_d"]))
        except (ValueError, KeyError, TypeError) as err:
            raise ValueError(f"{path}, line {k}: not a chain row ({err})") from None
        out[key] = row
    return [out[k] for k in sorted(out)]


def _cell(row: Row | None) -> str:
    if row is None:
        return ""
    if row["kind"] != "value":
        return f"{row['kind']} ({row['status']})"
    return (f"{row['h_stop_nominal_over_d']:.2f} ± {row['half_width_nominal_over_d']:.2f} "
            f"({row['h_stop_over_d']:.2f})")


def _mean(values: Sequence[float]) -> tuple[float, float]:
    """Mean and standard error (NaN for one value)."""
    n = len(values)
    if n == 0:
        return math.nan, math.nan
    m = sum(values) / n
    if n == 1:
        return m, math.nan
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1))
    return m, sd / math.sqrt(n)


def observation_table(rows: Iterable[Row], step_over_d: float = 0.5) -> str:
    """h_stop (N-based ± half bracket, measured in brackets) per (theta, seed) against
    T_obs, at one step; then per theta the mean over seeds and the move when T_obs doubles
    (the convergence rule: at most 0.25 d, or less than the bracket)."""
    rows = [r for r in rows if math.isclose(float(r["step_over_d"]), step_over_d)
            and r.get("prep", "cut") == "cut"]
    t_obs = sorted({float(r["observation_time"]) for r in rows})
    head = "| θ (°) | seed | " + " | ".join(f"T_obs {t:g} s" for t in t_obs) + " |"
    lines = [head, "|" + "---|" * (2 + len(t_obs))]
    by = {(float(r["theta"]), int(r["seed"]), float(r["observation_time"])): r for r in rows}
    thetas = sorted({float(r["theta"]) for r in rows})
    mean_of: dict[float, list[float]] = {}
    for th in thetas:
        seeds = sorted({int(r["seed"]) for r in rows if float(r["theta"]) == th})
        for s in seeds:
            lines.append(f"| {th:g} | {s} | " + " | ".join(_cell(by.get((th, s, t)))
                                                       for t in t_obs) + " |")
        means = []
        for t in t_obs:
            vals = [by[(th, s, t)]["h_stop_nominal_over_d"] for s in seeds
                    if (th, s, t) in by and by[(th, s, t)]["kind"] == "value"]
            means.append(_mean(vals) + (len(vals),))
        mean_of[th] = [m for m, _, _ in means]
        lines.append(f"| {th:g} | mean ± s.e. | " + " | ".join(
            "" if not n else f"{m:.2f}" + ("" if math.isnan(se) else f" ± {se:.2f}") +
            f" (n = {n})" for m, se, n in means) + " |")
    lines += ["", "Doubling T_obs (N-based, mean over seeds; cells are N-based h_stop/d ± "
              "half the bracket, the measured free surface in brackets):", ""]
    for th in thetas:
        moves = []
        ms = mean_of[th]
        for t1, t2, a, b in zip(t_obs, t_obs[1:], ms, ms[1:]):
            if math.isfinite(a) and math.isfinite(b) and math.isclose(t2, 2 * t1):
                moves.append(f"{t1:g} → {t2:g} s: {b - a:+.2f} d")
        lines.append(f"- θ = {th:g}°: " + ("; ".join(moves) if moves else "no pair"))
    return "\n".join(lines) + "\n"


def _grid(rows: Sequence[Row], column: str, label: str) -> str:
    """h_stop per (theta, seed) against the values of ``column``."""
    values = sorted({r[column] for r in rows}, key=lambda v: (isinstance(v, str), v))
    lines = ["| θ (°) | seed | " + " | ".join(f"{label} {v}" for v in values) + " |",
             "|" + "---|" * (2 + len(values))]
    by = {(float(r["theta"]), int(r["seed"]), r[column]): r for r in rows}
    for th, seed in sorted({(float(r["theta"]), int(r["seed"])) for r in rows}):
        lines.append(f"| {th:g} | {seed} | " + " | ".join(_cell(by.get((th, seed, v)))
                                                       for v in values) + " |")
    return "\n".join(lines) + "\n"


def step_table(rows: Iterable[Row], observation_time: float) -> str:
    """h_stop against the step Δh, at one T_obs, from the thick-flow entry."""
    rows = [{**r, "step": f"{float(r['step_over_d']):g} d"} for r in rows
            if r.get("prep", "cut") == "cut"
            and math.isclose(float(r["observation_time"]), observation_time)]
    if len({r["step"] for r in rows}) < 2:
        return "(no second step measured at this T_obs)\n"
    return _grid(rows, "step", "Δh")


def preparation_table(rows: Iterable[Row], observation_time: float,
                      step_over_d: float) -> str:
    """h_stop against the entry (cut, tilt, launch) at one T_obs and step."""
    rows = [{**r, "entry": str(r.get("prep", "cut"))} for r in rows
            if math.isclose(float(r["observation_time"]), observation_time)
            and math.isclose(float(r["step_over_d"]), step_over_d)]
    if len({r["entry"] for r in rows}) < 2:
        return "(no second entry measured at this T_obs and step)\n"
    return _grid(rows, "entry", "entry")


def cost_table(rows: Iterable[Row]) -> str:
    """Per chain: probes, bead-seconds of its own probes (the shared entry apart), the
    entry's, and LIGGGHTS CPU seconds of its own probes."""
    lines = ["| θ (°) | seed | entry | T_obs (s) | step (d) | probes | bead-s (own) | "
             "bead-s (entry) | CPU s (own) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        entry = float(r.get("entry_bead_seconds", 0.0))
        lines.append(f"| {float(r['theta']):g} | {r['seed']} | {r.get('prep', 'cut')} | "
                     f"{float(r['observation_time']):g}"
                     f" | {float(r['step_over_d']):g} | {r['n_probes']} | "
                     f"{float(r['bead_seconds']) - entry:,.0f} | {entry:,.0f} | "
                     f"{float(r['cpu_seconds']):,.0f} |")
    return "\n".join(lines) + "\n"


def extrapolate(t_obs: Sequence[float], h: Sequence[float]) -> tuple[float, float, float,
                                                                       float]:
    """(h_inf, its error, c, its error) of h(T) = h_inf - c / T fitted by least squares to
    h_stop at the observation times ``t_obs``; the errors from the residual scatter (NaN
    with fewer than three points)."""
    t, y = np.asarray(t_obs, float), np.asarray(h, float)
    if t.size < 2 or np.unique(t).size < 2:
        return math.nan, math.nan, math.nan, math.nan
    a = np.column_stack([np.ones_like(t), -1.0 / t])
    coef = np.linalg.lstsq(a, y, rcond=None)[0]
    if t.size < 3:
        return float(coef[0]), math.nan, float(coef[1]), math.nan
    resid = y - a @ coef
    cov = float(resid @ resid) / (t.size - 2) * np.linalg.inv(a.T @ a)
    err = np.sqrt(np.diag(cov))
    return float(coef[0]), float(err[0]), float(coef[1]), float(err[1])


def extrapolation_table(rows: Iterable[Row], step_over_d: float = 0.5) -> str:
    """Per theta: h_stop at infinite T_obs (:func:`extrapolate` over every bed's N-based
    h_stop), and the bias of each T_obs's mean against it."""
    rows = [r for r in rows if r["kind"] == "value" and r.get("prep", "cut") == "cut"
            and math.isclose(float(r["step_over_d"]), step_over_d)]
    t_obs = sorted({float(r["observation_time"]) for r in rows})
    lines = ["| θ (°) | points | h_stop(∞)/d | c (s d) | " +
             " | ".join(f"bias at {t:g} s" for t in t_obs) + " |",
             "|" + "---|" * (4 + len(t_obs))]
    for th in sorted({float(r["theta"]) for r in rows}):
        mine = [r for r in rows if float(r["theta"]) == th]
        h_inf, e_inf, c, e_c = extrapolate([r["observation_time"] for r in mine],
                                           [r["h_stop_nominal_over_d"] for r in mine])
        bias = []
        for t in t_obs:
            vals = [r["h_stop_nominal_over_d"] for r in mine
                    if math.isclose(float(r["observation_time"]), t)]
            bias.append(f"{_mean(vals)[0] - h_inf:+.2f} d" if vals else "")
        lines.append(f"| {th:g} | {len(mine)} | {h_inf:.2f} ± {e_inf:.2f} | "
                     f"{c:.2f} ± {e_c:.2f} | " + " | ".join(bias) + " |")
    return "\n".join(lines) + "\n"


def arrest_time_table(probes: Iterable[Row], observation_time: float) -> str:
    """The arrested probes cut from a flowing state, at one T_obs: their N-based height and
    when their arrest was called (s of flow), per (theta, seed)."""
    chosen = [p for p in probes if p["verdict"] == "arrested" and p.get("source") is not None
              and p.get("prep", "cut") == "cut" and p.get("variant", "default") == "default"
              and math.isclose(float(p["observation_time"]), observation_time)]
    lines = ["| θ (°) | seed | arrested at h/d (N-based): t_a (s) |", "|---|---|---|"]
    for th, seed in sorted({(float(p["theta"]), int(p["seed"])) for p in chosen}):
        mine = sorted((p for p in chosen if float(p["theta"]) == th and int(p["seed"]) == seed),
                      key=lambda p: p["h_nominal_over_d"])
        lines.append(f"| {th:g} | {seed} | " + ", ".join(
            f"{p['h_nominal_over_d']:.2f}: {p['t_arrest']:.2f}" for p in mine) + " |")
    return "\n".join(lines) + "\n"


def _default(rows: Iterable[Row]) -> list[Row]:
    return [r for r in rows if r.get("variant", "default") == "default"]


def variant_table(rows: Sequence[Row]) -> str:
    """Each variant's chains beside the default's of the same (theta, seed, T_obs, step,
    entry), with the move."""
    key = ("theta", "seed", "observation_time", "step_over_d", "prep")

    def k(r: Row) -> tuple:
        return tuple(str(r.get(c, "cut")) for c in key)

    base = {k(r): r for r in _default(rows)}
    lines = ["| variant | θ (°) | seed | T_obs (s) | h_stop (variant) | h_stop (default) | "
             "move (N-based) |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        if r.get("variant", "default") == "default":
            continue
        b = base.get(k(r))
        move = ""
        if b is not None and r["kind"] == b["kind"] == "value":
            move = f"{r['h_stop_nominal_over_d'] - b['h_stop_nominal_over_d']:+.2f} d"
        lines.append(f"| {r['variant']} | {float(r['theta']):g} | {r['seed']} | "
                     f"{float(r['observation_time']):g} | {_cell(r)} | {_cell(b)} | {move} |")
    return "\n".join(lines) + "\n"


def read_probes(path: str | Path) -> list[dict[str, Any]]:
    """The probes of a JSON-lines file (``benchmarks/hstop_protocol.py --collect``)."""
    path = files.require_readable(Path(path))
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def tables(rows: Sequence[Row], observation_time: float = 4.9,
           step_over_d: float = 0.5, probes: Sequence[Row] = ()) -> str:
    """Every table of the page, each under a heading of its own; the step and preparation
    tables at ``observation_time`` (the default's) and ``step_over_d``."""
    vibrated = [r for r in _default(rows) if float(r["gamma"]) > 0]
    default = [r for r in _default(rows) if float(r["gamma"]) == 0]
    out = ["### h_stop against the observation time (Γ = 0)", "",
           observation_table(default, step_over_d)]
    out += ["### h_stop at an infinite observation time", "",
            extrapolation_table(default, step_over_d)]
    longest = max((float(r["observation_time"]) for r in default), default=math.nan)
    if probes:
        out += [f"### When the arrests came (T_obs {longest:g} s)", "",
                arrest_time_table(probes, longest)]
    out += [f"### h_stop against the step (T_obs {observation_time:g} s)", "",
            step_table(default, observation_time)]
    out += [f"### h_stop against the preparation (T_obs {observation_time:g} s, "
            f"Δh {step_over_d:g} d)", "",
            preparation_table(default, observation_time, step_over_d)]
    if len(default) < len(rows):
        out += ["### Model variants on the same protocol", "", variant_table(rows)]
    if vibrated:
        lines = ["| θ (°) | Γ | seed | T_obs (s) | h_stop |", "|---|---|---|---|---|"]
        lines += [f"| {float(r['theta']):g} | {float(r['gamma']):g} | {r['seed']} | "
                  f"{float(r['observation_time']):g} | {_cell(r)} |" for r in vibrated]
        out += ["### Vibrated chains (Γ > 0)", "", "\n".join(lines) + "\n"]
    out += ["### Cost per chain", "", cost_table(default + vibrated)]
    return "\n".join(out)


def _eq1_of(hs: xr.Dataset, height: str) -> Any:
    """The Γ = 0 Eq. 1 fit (least squares) of one bed's chains on ``height``, or None."""
    for _, fit in flow_rule_fits(hs, height=height):
        if fit.extra.get("key") == "eq1" and float(fit.extra.get("gamma", -1)) == 0.0:
            return fit
    return None


def eq1_table(hstop: xr.Dataset) -> str:
    """Eq. 1 at Γ = 0 per bed (``seed``) on the N-based and the measured height: each
    parameter ± its fit's error, the mean over the beds ± its standard error, the paper's
    value and the verdict of that mean against the registry's band. A fit that failed says
    why and gives no number."""
    seeds = sorted({int(s) for s in np.asarray(hstop["seed"].values)})
    lines = ["| height | parameter | " + " | ".join(f"seed {s}" for s in seeds) +
             " | mean ± s.e. (n) | paper | verdict |", "|" + "---|" * (5 + len(seeds))]
    notes = []
    for height in ("N", "measured"):
        fits = {s: _eq1_of(hstop.isel(case=np.flatnonzero(hstop["seed"].values == s)),
                           height) for s in seeds}
        for par in EQ1:
            cells, vals = [], []
            for s in seeds:
                f = fits[s]
                if f is None or not f.converged:
                    cells.append("fit failed")
                    why = "no fit" if f is None else f.message
                    notes.append(f"{height}, seed {s}: {why}")
                    continue
                cells.append(f"{f.value(par):.3g} ± {f.std(par):.2g}")
                vals.append(f.value(par))
            m, se = _mean(vals)
            pv = lookup(par, "gamma=0")
            mean = "" if not vals else f"{m:.3g}" + ("" if math.isnan(se) else
                                                     f" ± {se:.2g}") + f" ({len(vals)})"
            verdict = laws.verdict(par, m, pv.value) if vals and pv is not None else ""
            lines.append(f"| {height} | {par} | " + " | ".join(cells) +
                         f" | {mean} | {pv.value if vals and pv else ''} | {verdict} |")
    out = "\n".join(lines) + "\n"
    if notes:
        out += "\n" + "\n".join(f"- {n}" for n in dict.fromkeys(notes)) + "\n"
    return out


def _value(row: Row | None) -> tuple[float, float, int]:
    """(mean, its standard error, realizations) of a fits.csv-like row; NaN where failed."""
    if row is None or str(row.get("status", "")) != "ok":
        return math.nan, math.nan, 0
    num = [float(row[k]) if str(row.get(k, "")).strip() else math.nan
           for k in ("value", "stderr_realizations")]
    n = int(float(row.get("n_realizations") or 0))
    return num[0], num[1], n


def _value_cell(v: float, se: float, n: int) -> str:
    if not math.isfinite(v):
        return "fit failed"
    return f"{v:.4g}" + (f" ± {se:.2g}" if math.isfinite(se) else "") + f" (n = {n})"


#: the headline parameters that rest on h_stop: Eq. 1, beta-tilde (with h_stop_eff), Gamma_c
HSTOP_PARAMETERS = ("theta1_deg", "theta2_deg", "L", "beta_tilde", "Gamma_c")


def _equation(law: str) -> str:
    """The paper's label of a law: its registry key's (``eq1`` -> ``Eq. 1``) or as given."""
    return laws.law(law).equation if law in laws.LAWS else law


def law_change_table(before: Sequence[Row], after: Sequence[Row], before_label: str,
                     after_label: str) -> str:
    """Each headline law that rests on h_stop, before and after a change of the h_stop
    protocol: the two means over realizations ± their standard errors, their difference in
    units of the two errors combined (the realization spread), and the paper's value.

    ``before`` and ``after`` are fits.csv rows (``law``, ``parameter``, ``condition``,
    ``value``, ``stderr_realizations``, ``n_realizations``, ``status``; ``before``'s law may
    be the paper's label, ``Eq. 1``); a row of ``after`` on the N-based height
    (``height=N``) is set beside the ``before`` row of the same condition without it (the
    earlier protocol had the measured height only)."""
    def key(row: Row) -> tuple[str, str, str]:
        cond = str(row["condition"]).replace("height=N, ", "").replace("height=measured, ", "")
        return _equation(str(row["law"])), str(row["parameter"]), cond

    old = {key(r): r for r in before}
    lines = [f"| law | parameter | height | condition | {before_label} | {after_label} | "
             "change / spread | paper |", "|" + "---|" * 8]
    for r in headline_records(after):
        if r["parameter"] not in HSTOP_PARAMETERS or applicable.is_not_applicable(
                str(r["status"])):
            continue
        lw, par, cond = key(r)
        b, a = _value(old.get((lw, par, cond))), _value(r)
        spread = math.hypot(b[1], a[1])
        change = (f"{(a[0] - b[0]) / spread:+.1f}" if math.isfinite(a[0] - b[0])
                  and spread > 0 else "")
        height = "N" if "height=N" in str(r["condition"]) else "measured"
        if par not in EQ1:
            height = "measured (θc)" if par != "Gamma_c" else "measured"
        paper = str(r.get("paper_value", "") or "")
        lines.append(f"| {lw} | {par} | {height} | {cond} | {_value_cell(*b)} | "
                     f"{_value_cell(*a)} | {change} | {paper if math.isfinite(a[0]) else ''} |")
    return "\n".join(lines) + "\n"
