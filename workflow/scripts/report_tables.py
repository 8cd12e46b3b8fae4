"""Snakemake adapter: the report's pages (granflow.present.report), from the rule's inputs only:
the fits, runs and cost tables and the one-page index linking them."""

from pathlib import Path

from granflow.core import joblog
from granflow.core.atomic import atomic_write_text
from granflow.present import report

log = joblog.start(snakemake.log[0])

out = snakemake.output
atomic_write_text(out.fits, report.fits_page(snakemake.input.fits))
atomic_write_text(out.runs, report.provenance_page(snakemake.input.profiles))
atomic_write_text(out.cost, report.cost_page(snakemake.input.benchmarks,
                                            snakemake.params.convergence))
figures = [f for f in snakemake.input.figures if str(f).endswith(".png")]
pages = [("fits beside the paper", out.fits), ("run provenance", out.runs), ("cost", out.cost)]
atomic_write_text(out.page, report.one_page(
    figures, snakemake.input.fits, "granflow: the paper's figures and fitted laws, this study's",
    links=[(label, Path(p).relative_to(Path(out.page).parent)) for label, p in pages],
    problems=report.run_problems(**snakemake.params.problems),
    not_drawn=list(snakemake.params.not_drawn)))
log(f"{len(figures)} figures, {len(snakemake.input.benchmarks)} benchmark files")
