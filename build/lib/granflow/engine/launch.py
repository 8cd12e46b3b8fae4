"""How a LIGGGHTS job is launched: the MPI launcher, its ranks, and its environment.

The policy the workflow applies to every simulate job (``workflow/rules/common.smk`` only
asks): a job of more than one rank runs under ``srun`` in a SLURM allocation and under
``mpirun`` otherwise (``GRANFLOW_MPIRUN`` in the environment wins, read by
:func:`granflow.engine.liggghts_run.command`); a one-rank job is an MPI singleton.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Mapping, MutableMapping, Sequence


def on_slurm(executor: str | None, environ: Mapping[str, str] = os.environ) -> bool:
    """True under snakemake-executor-plugin-slurm: submitting (the executor's name), or
    inside a SLURM job (whose job step runs an MPI job through a nested local Snakemake)."""
    return (executor or "").startswith("slurm") or "SLURM_JOB_ID" in environ


def mpi_launcher(ranks: int, executor: str | None,
                 environ: Mapping[str, str] = os.environ) -> str | None:
    """The ``mpi`` resource of a job of ``ranks`` ranks: ``srun`` under SLURM, ``mpirun``
    locally, None (the resource left out) for one rank: the SLURM plugin refuses ``mpi``
    with tasks = 1. Under SLURM the plugin then asks for ``tasks`` ranks, one CPU each;
    locally the rank count is the job's threads, which Snakemake caps at --cores."""
    if ranks < 2:
        return None
    return "srun" if on_slurm(executor, environ) else "mpirun"


def cpus_per_task(ranks: int, executor: str | None,
                  environ: Mapping[str, str] = os.environ) -> int:
    """CPUs per SLURM task: 1 for an MPI job (one per rank), else the job's threads."""
    return 1 if mpi_launcher(ranks, executor, environ) else ranks


#: variables of a SLURM job step that OpenMPI would join (see :func:`prepare`)
STEP_VARIABLES = ("PMIX_", "PMI_", "SLURM_")


def prepare(launcher: str | None, threads: int, tasks: int | None,
            environ: MutableMapping[str, str] = os.environ) -> int:
    """Set up ``environ`` for a job and return its MPI ranks.

    With a launcher, ``GRANFLOW_MPIRUN`` defaults to it, and inside a SLURM job the ranks
    are the job's ``tasks`` (what SLURM allocated, maybe across nodes); else the job's
    ``threads``. A one-rank job hides the SLURM job step: in a step (the plugin runs a
    one-rank job under ``srun -n1``) OpenMPI would join the step's PMIx/PMI rank 0, the
    first LIGGGHTS run does, the next one dies in MPI_Init.
    """
    ranks = int(threads)
    if launcher:
        environ.setdefault("GRANFLOW_MPIRUN", launcher)
        if environ.get("SLURM_JOB_ID"):
            ranks = int(tasks or ranks)
    if ranks == 1:
        for var in [v for v in environ if v.startswith(STEP_VARIABLES)]:
            del environ[var]
    return ranks


def describe(ranks: int, environ: Mapping[str, str] = os.environ) -> str:
    """One line for the job's log: its ranks and launcher."""
    launcher = environ.get("GRANFLOW_MPIRUN", "mpirun")
    return f"simulate: {ranks} MPI rank(s)" + (f" with {launcher!r}" if ranks > 1 else "")


def default_profile_refusal(argv: Sequence[str], executor: str | None, cores: object,
                            basedir: str | Path, workdir: str | Path = ".") -> str:
    """The refusal when a SLURM run inherits ``profiles/default``'s ``cores`` ('' if not).

    Snakemake loads profiles/default beside the Snakefile also next to ``--profile
    profiles/slurm``, and its ``cores: 2`` then caps every job's threads (the h_stop chains'
    MPI ranks) at 2. A ``--cores`` on the command line or a ``--workflow-profile`` is the
    user's choice and passes.
    """
    chosen = any(
        a in ("--cores", "-c", "--workflow-profile")
        or a.startswith(("--cores=", "--workflow-profile="))
        or re.fullmatch(r"-c[0-9]+", a)
        for a in argv
    )
    default = Path(basedir) / "profiles" / "default"
    here = Path(workdir) / "profiles" / "default"
    if (executor or "") != "slurm" or chosen or not (default.exists() or here.exists()):
        return ""
    return (f"a SLURM run with {default}'s cores: {cores} would cap every job's "
            "threads (MPI ranks) at that: that profile is for local runs; run "
            "`snakemake --profile profiles/slurm --workflow-profile none ...`")
