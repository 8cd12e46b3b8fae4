"""HTML tables for the reproduction report: fits beside the paper, run provenance, cost.

Each function returns a self-contained HTML page (inline style, no external resource) made
from the files it is given, nothing else: the workflow's ``report`` target writes them, the
one-page index (:func:`one_page`) linking the others, and Snakemake's own ``--report`` (run by
the user, not by a job) embeds them next to the figures. Every number comes from the results:
the paper's values are those of :mod:`granflow.core.paper_values`, carried in ``fits.csv``.
"""

from __future__ import annotations

import base64
import csv
import html
import json
import math
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

import xarray as xr
from matplotlib import image
from matplotlib.figure import Figure

from granflow.analysis import applicable
from granflow.analysis import headline as headline_table
from granflow.core import files
from granflow.core.atomic import atomic_write_text, replacing
from granflow.present.figures import registry, style

_STYLE = """
body { font-family: sans-serif; font-size: 13px; margin: 1em; }
table { border-collapse: collapse; }
th, td { border: 1px solid #bbb; padding: 3px 6px; text-align: right; }
th { background: #eee; }
td.text { text-align: left; }
tr.failed td { color: #999; }
tr.unsteady td { background: #fff3e0; }
caption { text-align: left; font-weight: bold; padding-bottom: 4px; }
"""


def _page(title: str, body: str) -> str:
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
            f"</title><style>{_STYLE}</style></head><body>{body}</body></html>\n")


def _num(value: str | float | None, digits: int = 4) -> str:
    if value is None or value == "":
        return ""
    x = float(value)
    if not math.isfinite(x):
        return ""
    return f"{x:.{digits}g}"


def _table(caption: str, header: Sequence[str], rows: Iterable[tuple[str, Sequence[str]]],
           text_columns: Sequence[int] = ()) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = []
    for css, cells in rows:
        tds = "".join(
            f"<td class='text'>{html.escape(c)}</td>" if i in text_columns
            else f"<td>{html.escape(c)}</td>" for i, c in enumerate(cells))
        body.append(f"<tr class='{css}'>{tds}</tr>")
    return (f"<table><caption>{html.escape(caption)}</caption><tr>{head}</tr>"
            f"{''.join(body)}</table>")


def fits_page(fits_csv: str | Path, not_applicable_note: bool = True) -> str:
    """The fit table: granflow's value +- std beside the paper's, the deviation, the status.

    The fits the study's grid cannot make are not rows: one sentence under the table says
    which (left out with ``not_applicable_note=False``, when the page says it elsewhere).
    """
    with open(fits_csv, newline="") as fh:
        every = list(csv.DictReader(fh))
    records = [r for r in every if not applicable.is_not_applicable(r["status"])]
    rows = []
    for r in records:
        ok = r["status"] == "ok"
        dev = _num(float(r["rel_deviation"]) * 100, 3) + " %" if r["rel_deviation"] else ""
        rows.append(("" if ok else "failed",
                     (r["parameter"], r["condition"], _num(r["value"]), _num(r["std"], 2),
                      r["n_points"], _num(r["paper_value"]), dev, r["status"])))
    n_ok = sum(r["status"] == "ok" for r in records)
    table = _table(f"Fitted laws: {n_ok} of {len(records)} fits converged",
                   ("parameter", "condition", "granflow", "std", "points", "paper",
                    "deviation", "status"), rows, text_columns=(0, 1, 7))
    note = ("<p>A failed fit shows no value: its status says why. The paper's values are "
            "typed once, with their source, in <code>granflow/core/paper_values.py</code>.</p>")
    na = applicable.sentence(every) if not_applicable_note else ""
    if na:
        note += f"<p>{html.escape(na)}</p>"
    return _page("granflow fits", table + note)


def provenance_page(profile_files: Sequence[str | Path]) -> str:
    """One row per run: what it is, whether it reached steady state, and what made it."""
    rows = []
    for path in profile_files:
        with xr.open_dataset(path) as ds:
            a = dict(ds.attrs)
        scene = json.loads(a.get("scene", "{}"))
        steady = bool(a.get("steady", 0))
        rows.append(("" if steady else "unsteady",
                     (str(a.get("scene_name", path)), "yes" if steady else "no",
                      str(a.get("steady_reason", "")), _num(a.get("simulated_time_s")),
                      _num(scene.get("timing", {}).get("dt")), _num(a.get("bed_coverage"), 3),
                      str(a.get("seed", "")), str(a.get("liggghts_version", "")),
                      str(a.get("granflow_version", "")), str(a.get("mpi_ranks", "")))))
    table = _table("Runs and their provenance",
                   ("scene", "steady", "reason", "simulated s", "dt requested (s)",
                    "bed coverage", "seed", "LIGGGHTS", "granflow", "ranks"), rows,
                   text_columns=(0, 2, 7, 8))
    return _page("granflow runs", table)


def cost_page(benchmark_files: Sequence[str | Path], convergence_csv: str | Path | None
              ) -> str:
    """Wall and CPU seconds per rule from Snakemake's benchmark files; the convergence table.

    Parameters
    ----------
    benchmark_files : sequence of str or Path
        Snakemake benchmark files in the workflow's one layout,
        ``.../benchmarks/<rule>/<job>.tsv`` (``<job>`` may hold directories): the rule is
        the directory under ``benchmarks``.
    convergence_csv : str or Path or None
        The convergence study's table, shown when the file exists.
    """
    per_rule: dict[str, list[float]] = {}
    for path in benchmark_files:
        parts = Path(path).parts
        under = [i for i, part in enumerate(parts[:-2]) if part == "benchmarks"]
        if not under:
            raise ValueError(f"{path}: not a benchmark file .../benchmarks/<rule>/<job>.tsv")
        rule = parts[under[-1] + 1]
        with open(path, newline="") as fh:
            rec = next(csv.DictReader(fh, delimiter="\t"), None)
        if rec is None:
            continue
        cpu = float(rec.get("cpu_time") or "nan")
        per_rule.setdefault(rule, [0.0, 0.0, 0])  # type: ignore[list-item]
        per_rule[rule][0] += float(rec["s"])
        per_rule[rule][1] += cpu if math.isfinite(cpu) else 0.0
        per_rule[rule][2] += 1  # type: ignore[operator]
    rows = [("", (rule, str(int(v[2])), _num(v[0]), _num(v[1])))
            for rule, v in sorted(per_rule.items())]
    total = [sum(v[0] for v in per_rule.values()), sum(v[1] for v in per_rule.values())]
    rows.append(("", ("total", str(sum(int(v[2]) for v in per_rule.values())),
                      _num(total[0]), _num(total[1]))))
    body = _table("Cost per rule (Snakemake benchmark files)",
                  ("rule", "jobs", "wall s (sum over jobs)", "CPU s"), rows, text_columns=(0,))
    if convergence_csv and Path(convergence_csv).exists():
        with open(convergence_csv, newline="") as fh:
            records = list(csv.DictReader(fh))
        if records:
            header = list(records[0])
            body += "<br>" + _table("Convergence study (error against the reference, cost)",
                                    header, [("", [str(r[h]) for h in header]) for r in records],
                                    text_columns=(0, 1))
    else:
        body += ("<p>The convergence study has not been run in this results tree: "
                 "<code>snakemake --cores 2 convergence</code>.</p>")
    return _page("granflow cost", body)


#: the figures the README shows (its fits: the registry's headline parameters)
HEADLINE_FIGURES = ("fig03", "fig05", "fig09", "fig13")


#: where ``granflow headline`` writes its Markdown and thumbnails (committed; never docs/)
HEADLINE_DIR = Path("reference") / "headline"


def command_line(seeds: Sequence[int], default_seeds: Sequence[int] | None) -> str:
    """The command that makes a run of ``seeds`` from the project's config, whose own
    realizations are ``default_seeds`` (None: unknown, the seeds are always written)."""
    command = "snakemake --cores 2"
    seeds = [int(s) for s in seeds]
    if seeds and (default_seeds is None or seeds != [int(s) for s in default_seeds]):
        command += f" --config 'seeds={seeds}'"
    return command


def made_by(results: str | Path, default_seeds: Sequence[int] | None = None
            ) -> tuple[str, str]:
    """(commit, command) of the run that wrote ``results``: the commit its fits.nc records
    in its provenance ("unknown" without one) and the command of the seeds on its ``seed``
    dimension (:func:`command_line`)."""
    commit, seeds = "", []
    fits_nc = Path(results) / "fits" / "fits.nc"
    if files.file_kind(fits_nc) != "missing":
        files.require_readable(fits_nc)
        with xr.open_dataset(fits_nc) as ds:
            commit = str(ds.attrs.get("granflow_git_commit", ""))[:7]
            seeds = [int(s) for s in ds["seed"].values] if "seed" in ds.coords else []
    return commit or "unknown", command_line(seeds, default_seeds)


def _thumbnail(src: Path, dst: Path, width_px: int) -> None:
    """Write ``src`` scaled to ``width_px`` wide, its aspect kept, as a PNG at ``dst``.

    The image is drawn once into a figure of that size (antialiased resampling), and the
    PNG replaces ``dst`` only when it is whole.
    """
    pixels = image.imread(src)
    h, w = pixels.shape[:2]
    height_px = max(1, round(h * width_px / w))
    dpi = 100
    fig = Figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_axis_off()
    ax.imshow(pixels, aspect="auto", interpolation="antialiased")
    with replacing(dst) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")


def headline(results: str | Path, out: str | Path = HEADLINE_DIR, *, commit: str,
             fidelity: str, width_px: int = style.MIN_WIDTH_PX,
             command: str = "snakemake --cores 2",
             ladder_csv: str | Path | None = None, rung: str = "quick-base20x20",
             with_ablation: bool = True, keep_fits: bool = False) -> str:
    """The headline figures at the README's width and a Markdown table of the fits in ``out``.

    Parameters
    ----------
    results
        A finished results tree (reads ``figures/``, ``tables/fits.csv``, ``ablation/``).
    out
        The directory written: ``headline.md``, the thumbnails ``figNN.png`` (linked as
        ``out/figNN.png``, so ``out`` is given relative to the README's directory) and,
        when the ablation ran and ``with_ablation``, ``ablation-table.md``.
    commit, fidelity, command
        The provenance line: the commit and preset that made the results, and the command.
    width_px
        Width of the thumbnails (the README shows them): the narrowest figure written,
        :data:`granflow.present.figures.style.MIN_WIDTH_PX`, by default.
    ladder_csv, rung
        With a ``ladder.csv``: quick's measured bias against ``rung`` beside each law.
    keep_fits
        Also copy ``tables/fits.csv`` and ``hstop/hstop.nc`` (where the run has one) into
        ``out``: the stored fits the table is made from (a test checks the README against
        them) and the h_stop the laws on it rest on.

    Returns
    -------
    str
        The Markdown of ``headline.md`` (matplotlib draws with Agg:
        granflow.present.figures.style).
    """
    results, out = Path(results), Path(out)
    # every input read and checked, every output checked writable, before the first write
    fits_csv = results / "tables" / "fits.csv"
    table = headline_table.markdown_of_csv(fits_csv, ladder_csv, rung)
    sources = [results / "figures" / f"{fig}.png" for fig in HEADLINE_FIGURES]
    sources = [files.require_readable(src) for src in sources
               if files.file_kind(src) != "missing"]
    ablation = results / "ablation" / "ablation.md"
    # the ablation table of docs/explanation/ablation.md, as the workflow wrote it
    ablation_text = files.require_readable(ablation).read_text() \
        if with_ablation and files.file_kind(ablation) != "missing" else None
    files.require_writable(out, "--out", directory=True)
    hstop_nc = results / "hstop" / "hstop.nc"
    kept = [f for f in (fits_csv, hstop_nc) if keep_fits and files.file_kind(f) != "missing"]
    pages = ["headline.md", *(["ablation-table.md"] if ablation_text is not None else []),
             *(f.name for f in kept)]
    files.require_all_writable([*(out / src.name for src in sources),
                                *(out / page for page in pages)])
    out.mkdir(parents=True, exist_ok=True)
    lines = [f"Made by commit `{commit}` with `fidelity: {fidelity}` "
             f"(`{command}`; the full set is in `results/figures/`).", ""]
    for src in sources:
        _thumbnail(src, out / src.name, width_px)
        lines.append(f"![{src.stem}]({out.as_posix()}/{src.name})")
    lines += ["", table.rstrip()]
    text = "\n".join(lines) + "\n"
    for f in kept:
        with replacing(out / f.name) as tmp:
            shutil.copyfile(files.require_readable(f), tmp)
    atomic_write_text(out / "headline.md", text)
    if ablation_text is not None:
        atomic_write_text(out / "ablation-table.md",
                          f"Made by commit `{commit}` with `fidelity: {fidelity}` "
                          f"(`snakemake --cores 2 ablation`, `{ablation}`).\n\n" + ablation_text)
    return text


def headline_summary(fits_csv: str | Path) -> str:
    """The headline's laws for the end-of-run summary: a line per row of the headline
    table (:func:`granflow.analysis.headline.markdown`), its value, n and verdict; empty
    without a readable fits.csv (the run did not get that far)."""
    if files.file_kind(fits_csv) != "a regular file":
        return ""
    try:
        table = headline_table.markdown_of_csv(fits_csv)
    except ValueError as err:  # the summary names the damage, it does not end the run
        return f"granflow headline: {err}"
    # the study's own page: RESULTS/report/headline.md beside RESULTS/tables/fits.csv
    page = Path(fits_csv).parent.parent / "report" / "headline.md"
    lines = [f"granflow headline ({page}):"]
    for row in table.splitlines()[2:]:
        if not row.startswith("| "):
            break
        law, parameter, condition, value, _, paper, _, verdict = [
            c.strip() for c in row.strip("|").split("|")][:8]
        shown = f"{value}, paper {paper}" if value and paper else value
        lines.append(f"  {law} {parameter} ({condition}): " +
                     (f"{shown}: {verdict}" if shown else verdict))
    return "\n".join(lines)


def _caption(name: str) -> str:
    return registry.caption(name)


def not_drawn_sentence(names: Sequence[str]) -> str:
    """One sentence: the paper's figures ``names`` are not drawn, and what each needs from
    the grid (:data:`granflow.present.figures.registry.NEEDS`)."""
    items = [f"{n} (needs {registry.NEEDS[n]})" if n in registry.NEEDS else n for n in names]
    return ("Not drawn, the study's grid does not feed them: " + "; ".join(items) + "."
            if items else "")


def one_page(figures: Sequence[str | Path], fits_csv: str | Path, title: str,
             links: Sequence[tuple[str, str | Path]] = (),
             problems: Sequence["Problem"] | None = None,
             not_drawn: Sequence[str] = ()) -> str:
    """Every figure (embedded PNG) and the fit table on one self-contained page.

    ``links`` are (label, relative path) pairs of the report's other pages, listed under the
    title; ``problems`` (:func:`run_problems`), what went wrong, under them; ``not_drawn``,
    the paper's figures the study's grid does not feed (not written), in one sentence
    (:func:`not_drawn_sentence`).
    """

    parts = [f"<h2>{html.escape(title)}</h2>"]
    if links:
        items = " &middot; ".join(f"<a href='{html.escape(str(href), quote=True)}'>"
                                  f"{html.escape(label)}</a>" for label, href in links)
        parts.append(f"<p>{items}</p>")
    if problems is not None:
        parts.append(summary_html(problems))
    if not_drawn:
        parts.append(f"<p>{html.escape(not_drawn_sentence(not_drawn))}</p>")
    for path in sorted(figures, key=lambda p: Path(p).stem):  # the paper's order: Fig. 2 first
        raw = Path(path).read_bytes()
        data = base64.b64encode(raw).decode()
        name = Path(path).stem
        # a wide figure (Fig. 2's three panels) two columns wide: at 340 px it is unreadable
        w, h = (int.from_bytes(raw[k:k + 4], "big") for k in (16, 20))
        width = 700 if raw[12:16] == b"IHDR" and w > 1.8 * h else 340
        parts.append(f"<figure style='display:inline-block;margin:4px;width:{width}px;"
                     "vertical-align:top;font-size:11px'>"
                     f"<img alt='{name}' "
                     f"src='data:image/png;base64,{data}' style='width:{width}px'>"
                     f"<figcaption><b>{name}</b> {html.escape(_caption(name))}"
                     "</figcaption></figure>")
    body = fits_page(fits_csv, not_applicable_note=problems is None)
    table = body[body.index("<table>"): body.rindex("</p>") + 4]
    return _page(title, "".join(parts) + "<br>" + table)


@dataclass(frozen=True)
class Problem:
    """One thing that went wrong in a run: what kind, which run or fit, the file to read."""

    kind: str  # "unsteady scene", "undecided h_stop chain", "failed fit" or "not applicable"
    what: str
    file: str


def _json_of(path: Path) -> dict | None:
    """The JSON object in ``path``, or None when it is not one (empty, cut short, garbage)."""
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def run_problems(results: str | Path, logs: str | Path, scenes: Sequence[str],
                 chains: Sequence[str]) -> list[Problem]:
    """The unsteady scenes, undecided h_stop chains and failed fits of a study so far.

    ``scenes`` and ``chains`` are run names (directories under ``results/scenes`` and
    ``results/hstop``); a run not finished yet is not listed. Scenes from their
    ``run/manifest.json``, chains from their ``hstop.json``, fits from
    ``tables/fits.csv``: a fit the grid cannot make is not a failure, and all of them are
    one item of kind "not applicable" (:func:`granflow.analysis.applicable.sentence`).
    """
    results, logs = Path(results), Path(logs)
    out: list[Problem] = []
    for name in scenes:
        manifest = results / "scenes" / name / "run" / "manifest.json"
        if not manifest.is_file():
            continue
        m = _json_of(manifest)
        if m is None:
            out.append(Problem("unreadable file", f"{name}: its manifest is not JSON "
                               "(a touched or damaged run: snakemake redoes it when deleted)",
                               str(manifest)))
            continue
        if not m.get("steady", False):
            reason = str((m.get("verdict") or {}).get("reason") or "not steady")
            out.append(Problem("unsteady scene", f"{name}: {reason}",
                               str(logs / "simulate" / f"{name}.log")))
    for name in chains:
        path = results / "hstop" / name / "hstop.json"
        if not path.is_file():
            continue
        s = _json_of(path)
        if s is None:
            out.append(Problem("unreadable file", f"{name}: its summary is not JSON", str(path)))
            continue
        n_und = int(s.get("n_undecided", 0) or 0)
        if s.get("status") in ("undecided", "stalled") or n_und:
            out.append(Problem("undecided h_stop chain",
                               f"{name}: {s.get('status')}, {n_und} probe(s) undecided, "
                               f"h_stop {s.get('kind')}", str(path)))
    fits = results / "tables" / "fits.csv"
    if fits.is_file():
        with open(fits, newline="") as fh:
            records = list(csv.DictReader(fh))
        for r in records:
            status = r.get("status", "ok")
            if status != "ok" and not applicable.is_not_applicable(status):
                out.append(Problem("failed fit", f"{r['parameter']} [{r['condition']}]: "
                                   f"{status}", str(logs / "fit_laws.log")))
        na = applicable.sentence(records)
        if na:
            out.append(Problem("not applicable", na, str(fits)))
    return out


def healed_problem(healed) -> Problem:
    """A damaged file of :func:`granflow.run.heal.heal`: rebuilt by the run, or still missing
    (an "unreadable file": not a target of this run, its job failed, or a dry run)."""
    if healed.rebuilt:
        return Problem("rebuilt damaged file", f"{healed.path}: {healed.why}", healed.aside)
    left = ("moved aside, not rebuilt by this run" if healed.moved
            else "not moved (a dry run, or it could not be)")
    return Problem("unreadable file", f"{healed.path}: {healed.why}; {left}", healed.aside)


def summary_text(problems: Sequence[Problem]) -> str:
    """The end-of-run summary for the terminal: counts, then one line per problem."""
    kinds = ("unsteady scene", "undecided h_stop chain", "failed fit", "unreadable file",
             "rebuilt damaged file")
    counts = ", ".join(f"{sum(p.kind == k for p in problems)} {k}s" for k in kinds)
    lines = [f"granflow summary: {counts}"]
    lines += [f"  {p.kind}: {p.what}  (see {p.file})" for p in problems
              if p.kind != "not applicable"]
    lines += [f"  {p.what}  (see {p.file})" for p in problems if p.kind == "not applicable"]
    return "\n".join(lines)


def summary_html(problems: Sequence[Problem]) -> str:
    """The end-of-run summary as a table for the report's index page."""
    na = "".join(f"<p>{html.escape(p.what)}</p>" for p in problems
                 if p.kind == "not applicable")
    wrong = [p for p in problems if p.kind != "not applicable"]
    if not wrong:
        return ("<p>Every scene reached steady state, every h_stop chain was decided and "
                "every fit the grid can make converged.</p>" + na)
    return _table(f"What went wrong: {len(wrong)} item(s)", ("kind", "what", "look at"),
                  [("unsteady" if p.kind != "failed fit" else "failed",
                    (p.kind, p.what, p.file)) for p in wrong], text_columns=(0, 1, 2)) + na
