"""An h_stop chain of either protocol as the workflow runs it: one step, and its summary.

``hstop.protocol`` picks the protocol: ``step_down`` (the paper's, :mod:`granflow.run.stepdown_run`)
or ``bisection`` (the earlier one, :mod:`granflow.run.hstop`, kept to measure one against the
other). A step file says which protocol wrote it, so a summary never reads one as the other.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from granflow.run import hstop, stepdown, stepdown_run


def step(previous: str | Path | None, output: str | Path, *, protocol: str,
         scene_params: Mapping, n_min: int, n_max: int, root: str | Path,
         settings: Mapping[str, Any], mpi_ranks: int = 1,
         neighbours: Sequence[Mapping[str, Any]] = (),
         log: Callable[[str], None] = print) -> dict[str, Any]:
    """Run the chain's next probe under ``protocol`` and write its step file ``output``.

    ``settings``: the ``hstop`` keys of the protocol (:func:`granflow.model.sweep.hstop_settings`).
    """
    if protocol == stepdown.PROTOCOL:
        return stepdown_run.chain_step(previous, output, scene_params=scene_params,
                                       n_min=n_min, n_max=n_max, root=root, settings=settings,
                                       mpi_ranks=mpi_ranks, neighbours=neighbours, log=log)
    if protocol == "bisection":
        return hstop.hstop_step(previous, output, scene_params=scene_params, n_min=n_min,
                                n_max=n_max, probe_root=root, threshold=settings["threshold"],
                                window=settings["window"], probe_time=settings["probe_time"],
                                tolerance_over_d=settings["tolerance_over_d"],
                                mpi_ranks=mpi_ranks, neighbours=neighbours, log=log)
    raise ValueError(f"config key 'hstop.protocol' = {protocol!r}: allowed step_down, "
                     "bisection")


def run_chain(root: str | Path, *, protocol: str, scene_params: Mapping, n_min: int,
              n_max: int, settings: Mapping[str, Any], mpi_ranks: int = 1,
              neighbours: Sequence[Mapping[str, Any]] = (),
              log: Callable[[str], None] = print) -> Path:
    """The whole chain in ``root``, one :func:`step` after another as the workflow's
    checkpoints run them, until its status is no longer ``"probing"`` or
    ``settings["max_probes"]`` steps are done; a killed chain resumes at its last finished
    step (and its probe at the last finished segment). Returns the last step file."""
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    previous = None
    for k in range(int(settings["max_probes"])):
        path = root / f"step~{k}.json"
        if not path.exists():
            step(previous, path, protocol=protocol, scene_params=scene_params, n_min=n_min,
                 n_max=n_max, root=root, settings=settings, mpi_ranks=mpi_ranks,
                 neighbours=neighbours, log=log)
        previous = path
        if json.loads(path.read_text())["status"] != "probing":
            break
    if previous is None:
        raise ValueError(f"hstop.max_probes = {settings['max_probes']!r}: no step to run")
    return previous


def summary(step_json: str | Path, *, theta: float, gamma: float, lambda_over_d: float,
            tolerance_over_d: float) -> dict[str, Any]:
    """The h_stop of a finished chain of either protocol (the step file says which)."""
    record = json.loads(Path(step_json).read_text())
    if record.get("protocol") == stepdown.PROTOCOL:
        return stepdown_run.summary(step_json, theta=theta, gamma=gamma,
                                    lambda_over_d=lambda_over_d)
    out = hstop.hstop_summary(step_json, theta=theta, gamma=gamma,
                              lambda_over_d=lambda_over_d, tolerance_over_d=tolerance_over_d)
    return {**out, "protocol": "bisection"}
