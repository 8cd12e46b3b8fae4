"""Adapter: one job of the convergence study (granflow.studies.convergence) -> rows.json."""

from pathlib import Path

from granflow.core import joblog
from granflow.core.atomic import atomic_write_text
from granflow.run.rundir import last_segment
from granflow.studies import convergence

# die_with_job: a job whose Snakemake is killed stops writing its run directory
log = joblog.start(snakemake.log[0], die_with_job=True)  # noqa: F821
config = snakemake.params.config  # noqa: F821 -- the sections the study reads (common.smk)
job = convergence.Job(**snakemake.params.job)  # noqa: F821
out = Path(snakemake.output[0])  # noqa: F821
if job.kind in convergence.KINDS:
    rows = convergence.run_scene_job(config, job, out.parent, log=log)
elif job.kind == "short":
    default_dir = Path(snakemake.input.default).parent  # noqa: F821
    restart, _ = last_segment(default_dir / "run")
    log(f"short run from {restart}")
    rows = convergence.run_scene_job(config, job, out.parent, restart_from=restart, log=log)
elif job.kind == "hstop":
    rows = convergence.run_hstop_job(config, job, out.parent, log=log)
else:
    rows = convergence.run_restitution_job(config, job, log=log)
atomic_write_text(out, convergence.job_json(rows))
log(f"{len(rows)} rows written to {out}")
