"""The tables of the results pages (docs/explanation/) that are printed from the data stored
under ``reference/`` or from the code itself: ``granflow tables NAME`` prints one block,
``granflow tables NAME --page`` writes it into its page between ``<!-- NAME:begin -->`` and
``<!-- NAME:end -->``; a test holds each page to what the command prints.

Blocks (:data:`BLOCKS`):

- ``ladder-rungs``: the fidelity ladder's rungs and their ``granflow estimate`` prices;
- ``ladder-stored``: the ladder's stored study (20d x 20d, bed 2: its laws, its h_stop chains
  beside the stored chains of bed 3, Eq. 1 at Gamma = 0.21 per bed, its measured cost);
- ``cost-presets``: ``granflow estimate`` of each preset of the default grid.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

import xarray as xr

from granflow.analysis import headline, laws
from granflow.analysis.sweep_fits import flow_rule_fits
from granflow.core import files, paper_values
from granflow.core.atomic import atomic_write_text
from granflow.model import config as gconfig
from granflow.model import cost as gcost
from granflow.run.hstop import collect_hstop
from granflow.studies import ladder

__all__ = ["BLOCKS", "block", "begin_marker", "end_marker", "replace_block", "rung_table",
           "stored_ladder_tables", "preset_prices", "page_block"]

#: the stored ladder study and the stored chains of a third bed (reference/README.md)
LADDER_STUDY = Path("reference") / "ladder-studies" / "quick-base20x20" / "seed~2"
LADDER_CHAINS = Path("reference") / "ladder-chains" / "quick-base20x20-seed~3"
#: the particle diameter of the quick presets (m): the stored chains' h_stop in metres only
D = 0.006
#: the presets of config/presets/ the cost table prices (the ladder's are on its page)
PRESETS = ("smoke", "quick", "paper")


def begin_marker(name: str) -> str:
    return f"<!-- {name}:begin -->"


def end_marker(name: str) -> str:
    return f"<!-- {name}:end -->"


def _config(root: Path) -> Path:
    return root / "config" / "config.yaml"


def _num(x: float) -> str:
    return f"{x:,.0f}" if abs(x) >= 1000 else f"{x:.3g}"


def _range(p: Mapping[str, float], scale: float = 1.0) -> str:
    return f"{_num(p['lower'] * scale)} – {_num(p['upper'] * scale)}"


def rung_table(root: Path) -> str:
    """The ladder's rungs (granflow.studies.ladder.RUNGS), what each changes against quick,
    its seeds and its price: ``granflow estimate`` of the rung's preset for one seed (the
    default grid; a study of one seed), and that times its seeds."""
    lines = ["| rung | changes against quick | fits | seeds | price, one seed (core-h) "
             "| price, its seeds |", "|---|---|---|---|---|---|"]
    total = {"lower": 0.0, "upper": 0.0}
    for r in ladder.RUNGS:
        p = ladder.priced(r, _config(root))
        n = len(r.seeds)
        for b in total:
            total[b] += p[b] * n
        parts = "every law" if r.parts == "all" else "h_stop chains only"
        lines.append(f"| `{r.name}` | {r.knob} | {parts} | "
                     f"{', '.join(str(s) for s in r.seeds)} | {_range(p)} | {_range(p, n)} |")
    lines += ["", f"The whole ladder, every rung at its seeds: {_range(total)} core-hours "
                  "(`granflow estimate`, lower – upper bound)."]
    return "\n".join(lines) + "\n"


def preset_prices(root: Path) -> str:
    """``granflow estimate`` of the default grid at each preset of :data:`PRESETS`, one
    seed: core-hours and wall time on 2 cores, both bounds."""
    lines = ["| preset | core-hours, lower – upper | wall on 2 cores (h), lower – upper |",
             "|---|---|---|"]
    for name in PRESETS:
        cfg = gconfig.load(_config(root), overrides={"fidelity": name, "seeds": [1]})
        est = {b: gcost.estimate(cfg, b) for b in gcost.BOUNDS}
        ch = {b: e.core_seconds / 3600.0 for b, e in est.items()}
        wall = {b: e.wall_seconds(2) / 3600.0 for b, e in est.items()}
        lines.append(f"| `{name}` | {_range(ch)} | {_range(wall)} |")
    return "\n".join(lines) + "\n"


def _hstop_cell(case: xr.Dataset | None) -> str:
    if case is None:
        return "not run"
    kind = str(case["kind"].values)
    h, w = float(case["h_stop_over_d"]), float(case["half_width_over_d"])
    if kind == "value":
        return f"{h:.2f} ± {w:.2f}"
    if kind == "upper_bound":
        return f"< {h:.2f}"
    if kind == "lower_bound":
        return f"> {h:.2f}"
    return kind.replace("_", " ")


def _cases(ds: xr.Dataset) -> dict[tuple[float, float], xr.Dataset]:
    return {(round(float(ds["theta"][i]), 6), round(float(ds["gamma"][i]), 6)): ds.isel(case=i)
            for i in range(ds.sizes["case"])}


def _chains(root: Path) -> xr.Dataset:
    paths = sorted((root / LADDER_CHAINS).glob(
        "results/hstop/theta~*/gamma~*/dl~*/p~*/seed~*/hstop.json"))
    if not paths:
        raise FileNotFoundError(f"no hstop.json under {root / LADDER_CHAINS}")
    return collect_hstop([json.loads(p.read_text()) for p in paths], d=D)


def _paper_hstop(theta: float, gamma: float) -> str:
    cond = f"gamma={gamma:g}"
    got = [paper_values.lookup(p, cond) for p in ("theta1_deg", "theta2_deg", "L")]
    if any(g is None or g.condition != cond for g in got):
        return ""
    h = float(laws.flow_rule_hstop(theta, *(g.value for g in got)))
    return f"{h:.2f}" if math.isfinite(h) and h > 0 else ""


def _records(path: Path) -> list[dict[str, str]]:
    return headline.read_table(path, headline.FITS_COLUMNS, "fits.csv")


def _law_rows(records: Iterable[Mapping[str, str]]) -> list[str]:
    lines = ["| " + " | ".join(headline.HEADER) + " |", "|" + "---|" * len(headline.HEADER)]
    for r in records:
        lines.append("| " + " | ".join(c.replace("|", "/") for c in headline.row_cells(r))
                     + " |")
    return lines


def _message(text: str) -> str:
    """A fit's message with numbers below 1e-6 written as 0 (a bound reached to rounding)."""
    return re.sub(r"-?\d+(\.\d+)?e-(0[7-9]|[1-9]\d)", "0", text)


def _eq1_cell(fit) -> str:
    if not fit.converged:
        return f"failed: {_message(fit.message)}"
    return ", ".join(f"{k} {v:.4g} ± {fit.stds[k]:.2g}" for k, v in fit.params.items())


def _eq1_csv_cell(records: list[Mapping[str, str]], law: str, condition: str) -> str:
    mine = [r for r in records if r["law"] == law and r["condition"] == condition]
    if not mine:
        return "not fitted"
    if any(r["status"] != "ok" for r in mine):
        return mine[0]["status"]
    return ", ".join(f"{r['parameter']} {float(r['value']):.4g} ± {float(r['std']):.2g}"
                     for r in mine)


def stored_ladder_tables(root: Path) -> str:
    """The ladder's stored data (reference/ladder-studies/, reference/ladder-chains/):
    the 20d x 20d study of bed 2 (its laws as the headline shows them, its cost), its h_stop
    chains beside the stored Gamma = 0.21 chains of bed 3 and the paper's Eq. 1, and Eq. 1
    at Gamma = 0.21 of each bed (bed 2 from its fits, bed 3 fitted with the workflow's own
    call, granflow.analysis.sweep_fits.flow_rule_fits)."""
    study = root / LADDER_STUDY
    records = _records(study / "fits.csv")
    cost = json.loads((study / "cost.json").read_text())
    with xr.open_dataset(study / "hstop.nc") as ds:
        bed2 = _cases(ds.load())
        commit = str(ds.attrs.get("granflow_git_commit", ""))[:7]
    chains = _chains(root)
    bed3 = _cases(chains)

    out = [f"Printed by `granflow tables ladder-stored` from `{LADDER_STUDY.as_posix()}/` "
           f"(made at commit `{commit}`) and `{LADDER_CHAINS.as_posix()}/`.", "",
           "#### 20d × 20d, bed 2: its laws", ""]
    shown = [r for r in records if r["law"] in ("eq1", "eq1_censored")
             and "height=" not in r["condition"]]
    shown += [r for r in headline.headline_records(records) if r not in shown]
    shown += [r for r in records if r["law"] == "phi_bulk"]
    out += _law_rows(shown)
    out += ["", f"Its measured cost (`cost.json`): {cost['run_core_hours']:.2f} core-hours of "
                f"MPI ranks × wall time over {int(cost['n_runs'])} LIGGGHTS runs, "
                f"{cost['particle_steps']:.3g} particle-steps, {int(cost['n_jobs'])} jobs "
                f"holding {cost['job_hours']:.2f} hours of wall time; Snakemake's "
                f"`cpu_time` reads {cost['core_hours']:.2f} core-hours."]

    out += ["", "#### h_stop on 20d × 20d", "",
            "h/d ± the final bracket's half-width; the paper's Eq. 1 with its own θ1, θ2, L "
            "at that Γ.", "",
            "| θ (°) | Γ | bed 2 | bed 3 | the paper's Eq. 1 |", "|---|---|---|---|---|"]
    for key in sorted(set(bed2) | set(bed3), key=lambda k: (k[1], k[0])):
        theta, gamma = key
        out.append(f"| {theta:g} | {gamma:g} | {_hstop_cell(bed2.get(key))} | "
                   f"{_hstop_cell(bed3.get(key))} | {_paper_hstop(theta, gamma)} |")

    out += ["", "#### Eq. 1 at Γ = 0.21, bed by bed", "",
            "| bed | least squares | with the bounds as censored points |", "|---|---|---|"]
    g21 = "gamma=0.21, lambda_over_d=3"
    out.append(f"| 2 | {_eq1_csv_cell(records, 'eq1', g21)} | "
               f"{_eq1_csv_cell(records, 'eq1_censored', 'eq1=censored, ' + g21)} |")
    fits3 = {cond: fit for cond, fit in flow_rule_fits(chains)}
    out.append(f"| 3 | {_eq1_cell(fits3[g21])} | "
               f"{_eq1_cell(fits3['eq1=censored, ' + g21])} |")
    return "\n".join(out) + "\n"


#: the default run's measured cost (benchmarks/default_run.py --json)
DEFAULT_RUN = Path("reference") / "speed" / "default-run.json"


def _minutes(seconds: float) -> str:
    return f"{seconds / 60:.0f} min" if math.isfinite(seconds) else "not measured"


def default_run_table(root: Path) -> str:
    """The default run from an empty ``results/`` (reference/speed/default-run.json): its
    wall time, peak memory and disk beside the cost banner's prediction, then where the
    time went, part by part (core-seconds = each job's wall x its MPI ranks, from the
    Snakemake benchmark files) with the bead-seconds each part simulated."""
    data = json.loads(files.require_readable(root / DEFAULT_RUN).read_text())
    wall = float(data["wall_s"])
    pred = data["predicted_wall_s"]
    calibrated = next(k for k in pred if k.startswith("expected, calibrated"))
    lines = [f"Seeds {data['seeds']}: {data['scene_runs']} scene runs and {data['chains']} "
             f"h_stop chains, exit status {data['exit_status']}; made by commit "
             f"`{data.get('commit', 'unknown')}` on {data.get('machine', 'an unstated machine')}"
             ".", "",
             "| | measured | cost banner |", "|---|---|---|",
             f"| wall time on 2 cores | {_minutes(wall)} | lower {_minutes(pred['lower'])}, "
             f"expected {_minutes(pred['expected'])} ({pred['expected'] / wall - 1:+.0%}), "
             f"upper {_minutes(pred['upper'])} |",
             f"| the same, the expected fraction {calibrated.split(', ')[1]} | | "
             f"{_minutes(pred[calibrated])} ({pred[calibrated] / wall - 1:+.0%}) |",
             f"| peak memory of the run's processes | {data['peak_rss_mb'] / 1024:.2f} GB | |",
             f"| disk at the peak, left at the end | {data['peak_disk_mb'] / 1024:.2f} GB, "
             f"{data['disk_left_mb'] / 1024:.2f} GB | |", "",
             "| part | core-seconds | share | bead-seconds |", "|---|---|---|---|"]
    core = data["core_s"]
    total = sum(core.values())
    beads = data["bead_seconds"]
    for key, label, bead in (("simulate", "scenes: simulate", beads["scenes"]),
                             ("reduce_profiles", "scenes: reduce_profiles", None),
                             ("hstop_step", "h_stop chains: hstop_step", beads["chains"]),
                             ("other", "fits, figures, report and summaries", None)):
        lines.append(f"| {label} | {core[key]:,.0f} | {core[key] / total:.0%} | "
                     + (f"{bead:,.0f} |" if bead is not None else "|"))
    lines.append(f"| total | {total:,.0f} | | {beads['scenes'] + beads['chains']:,.0f} |")
    lines += ["", f"Of the chains' {core['hstop_step']:,.0f} core-seconds, LIGGGHTS itself "
                  f"used {data['chain_liggghts_cpu_s']:,.0f} CPU-seconds "
                  f"({data['chain_liggghts_cpu_s'] / core['hstop_step']:.0%}); the rest is "
                  "each probe's start-up (one LIGGGHTS start per segment, the restart read "
                  "and written, the verdict read from the segment's dump) and the job's own."]
    if "levers" in data:
        lines += ["", *lever_lines(data["levers"])]
    return "\n".join(lines) + "\n"


def lever_lines(levers: dict[str, Any]) -> list[str]:
    """The levers of the default run's wall time, each as measured on that run
    (benchmarks/default_run_levers.py)."""
    ch, sc, st = levers["chain_entry"], levers["scene_stop"], levers["settle"]
    po, al = levers["probe_overhead"], levers["all_contents"]
    total = ch["chain_bead_s"] + sc["scene_bead_s"]
    rows = [
        ("entering each chain near its answer",
         f"{ch['fresh_piles']} of the chains' {ch['probes']} probes are fresh piles (a chain "
         "climbs by fresh piles, then thins from the last)",
         f"{ch['fresh_share']:.0%} of the chains' {ch['chain_bead_s']:,.0f} bead-seconds"),
        ("scenes stop at steady state plus their averaging time",
         f"{sc['scenes']} scenes, {sc['unsteady']} of them never steady (run to max_time)",
         f"{sc['scene_bead_s']:,.0f} bead-seconds against {sc['run_to_max_time_bead_s']:,.0f}"
         f" run to max_time ({sc['scene_bead_s'] / sc['run_to_max_time_bead_s'] - 1:+.0%}); "
         f"{sc['averaged_past_average_time_bead_s']:,.0f} averaged past average_time"),
        ("one settled pack per (seed, bed, bead count)",
         f"{st['fresh_settles']} fresh settles of {st['distinct_seed_bed_beads']} distinct "
         "(seed, bed, bead count); not shared (each settle ends tilted to its own angle)",
         f"{st['settle_bead_s']:,.0f} bead-seconds ({st['settle_bead_s'] / total:.0%} of "
         "all): the most sharing could save"),
        ("nothing in `all` that feeds no law, figure or table",
         f"{al['points']} scene points, each drawn in at least one figure" if not
         al["feeding_no_figure"] else f"{len(al['feeding_no_figure'])} of {al['points']} "
         f"scene points feed no figure: {', '.join(al['feeding_no_figure'])}",
         "every chain feeds h_stop(θ), so Eq. 1, Fig. 3 and Γ_c"),
        ("one LIGGGHTS start per segment (the probes' overhead)",
         f"{po['segments']:,} segments in {po['jobs']} chain jobs",
         f"LIGGGHTS' loops {po['liggghts_loop_s']:,.0f} s of the probes' "
         f"{po['probe_wall_s']:,.0f} s: {po['per_segment_overhead_s']:.2f} s a segment and "
         f"{po['per_job_overhead_s']:.2f} s a job around them"),
    ]
    if "cores_busy" in levers:
        cb = levers["cores_busy"]
        rows.append(("both cores busy to the end",
                     "the longest chains first (priority), the scenes around them",
                     f"jobs held {cb['utilisation']:.0%} of {cb['cores']} x the wall time; a "
                     f"core idle for the last {cb['tail_with_a_core_idle_s']:.0f} s"))
    return ["| lever | in this run | measured |", "|---|---|---|",
            *(f"| {a} | {b} | {c} |" for a, b, c in rows)]


#: each shipped target's banner beside its measured wall time (benchmarks/target_walls.py)
TARGETS = Path("reference") / "speed" / "targets.json"


def _wall(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.2f} h"


def target_walls_table(root: Path) -> str:
    """Each measured target (reference/speed/targets.json): the wall time its run took from
    an empty ``results/``, beside the cost banner's range as the run printed it; whether the
    range holds it and the expected value over the measured. A run measured before the cost
    model changed has a second row: the banner a later commit prints for the same plan."""
    data = json.loads(files.require_readable(root / TARGETS).read_text())
    lines = ["| target | command | measured wall (run's commit) | banner: lower, expected, "
             "upper | in the range | expected / measured | banner of | time left, worst "
             "after 10 % of the work |", "|---|---|---|---|---|---|---|---|"]

    def row(name: str, rec: dict[str, Any], banner: dict[str, Any], inside: bool,
            ratio: float, of: str) -> str:
        b = banner["printed"]
        status = "" if rec["exit_status"] == 0 else f", exit {rec['exit_status']}"
        worst = rec["clock"]["worst_ratio_after_10pct"]
        clock = ("no progress line" if worst is None else f"{worst:.2f}x off") \
            if of == "the run" else ""
        return (f"| {name} | `{rec['command']}` | {_wall(rec['wall_s'])} "
                f"(`{rec['commit']}`{status}) | {b['lower']}, {b['expected']}, {b['upper']} | "
                f"{'yes' if inside else 'no'} | {ratio:.2f} | {of} | {clock} |")

    measured = {k: v for k, v in data.items() if v.get("wall_s") is not None}
    for name, rec in sorted(measured.items(), key=lambda kv: kv[1]["wall_s"]):
        lines.append(row(name, rec, rec["banner"], rec["inside_range"],
                         rec["expected_over_measured"], "the run"))
        now = rec.get("banner_now")
        if now is not None:
            lines.append(row(name, rec, now, now["inside_range"], now["expected_over_measured"],
                             f"`{now['commit']}`, the same plan (`-n`)"))
    for name, rec in sorted(((k, v) for k, v in data.items() if k not in measured),
                            key=lambda kv: kv[1]["banner"]["expected_s"]):
        b = rec["banner"]["printed"]
        lines.append(f"| {name} | `{rec['command']}` | not run: {rec['not_run']} | "
                     f"{b['lower']}, {b['expected']}, {b['upper']} | | | `{rec['commit']}` "
                     "(`-n`) | |")
    return "\n".join(lines) + "\n"


#: block name -> (its page, relative to the project root; the function printing it)
BLOCKS: dict[str, tuple[str, Callable[[Path], str]]] = {
    "ladder-rungs": ("docs/explanation/ladder.md", rung_table),
    "ladder-stored": ("docs/explanation/ladder.md", stored_ladder_tables),
    "cost-presets": ("docs/explanation/measurements.md", preset_prices),
    "default-run": ("docs/explanation/speed.md", default_run_table),
    "targets": ("docs/explanation/speed.md", target_walls_table),
}


def block(name: str, root: str | Path) -> str:
    """The text of block ``name`` printed from the project at ``root``."""
    if name not in BLOCKS:
        raise ValueError(f"table block {name!r}: no such block; allowed: {sorted(BLOCKS)}")
    return BLOCKS[name][1](Path(root))


def page_block(text: str, name: str) -> str:
    """What stands between block ``name``'s markers in a page's ``text``."""
    begin, end = begin_marker(name), end_marker(name)
    if begin not in text or end not in text.split(begin, 1)[1]:
        raise ValueError(f"no {begin} ... {end} markers")
    return text.split(begin, 1)[1].split(end, 1)[0]


def replace_block(text: str, name: str, body: str) -> str:
    """``text`` with block ``name``'s markers holding ``body``."""
    old = page_block(text, name)
    begin = begin_marker(name)
    return text.replace(begin + old + end_marker(name),
                        begin + "\n" + body.rstrip("\n") + "\n" + end_marker(name), 1)



#: the project root (where reference/ and docs/ stand beside src/)
ROOT = Path(__file__).resolve().parents[3]


def _cmd_tables(args) -> int:
    root = Path(args.root)
    text = block(args.name, root)
    if not args.page:
        print(text, end="")
        return 0
    page = root / BLOCKS[args.name][0]
    # the page is read and checked writable before it is replaced, whole or not at all
    new = replace_block(files.require_readable(page).read_text(), args.name, text)
    files.require_writable(page, "--page")
    atomic_write_text(page, new)
    print(f"wrote {page}")
    return 0


def add_parser(sub) -> None:
    """``granflow tables NAME [--page] [--root DIR]`` on the CLI's subparsers ``sub``."""
    tb = sub.add_parser("tables", help="a results page's tables from the stored data under "
                                       "reference/ (or from the code): "
                                       + ", ".join(f"{n} ({p})" for n, (p, _) in
                                                   BLOCKS.items()))
    tb.add_argument("name", choices=sorted(BLOCKS), help="the block to print")
    tb.add_argument("--page", action="store_true",
                    help="write it into its page between its markers instead of printing it")
    tb.add_argument("--root", default=str(ROOT), help="project root (default %(default)s)")
    tb.set_defaults(func=_cmd_tables)
