"""The parameter grid of a validated config: scene points, their names and their Scenes.

A scene's name is its directory: ``theta~24/N~625/gamma~0/dl~0.333``, where N is the
number of flowing beads actually simulated (the Table 2 N scaled from the paper's 20d x 100d
base to the preset's base at the same h/d).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from granflow.scene import (Bed, Box, Material, Scene, Timing, Vibration, scale_paper_n)


def fmt(value: float) -> str:
    """Shortest exact-looking text of a parameter value: 24 -> '24', 0.021 -> '0.021'."""
    return f"{value:.6g}"


@dataclass(frozen=True)
class ScenePoint:
    """One (theta, N, Gamma, d/lambda) point of the grid."""

    row: str
    regime: str
    theta: float
    n_paper: int
    n: int
    gamma: float
    lambda_over_d: float

    @property
    def dl(self) -> str:
        return f"{1.0 / self.lambda_over_d:.3f}"

    @property
    def wildcards(self) -> dict[str, str]:
        return {"theta": fmt(self.theta), "N": str(self.n), "gamma": fmt(self.gamma),
                "dl": self.dl}

    @property
    def name(self) -> str:
        w = self.wildcards
        return f"theta~{w['theta']}/N~{w['N']}/gamma~{w['gamma']}/dl~{w['dl']}"


def box(config: Mapping[str, Any]) -> Box:
    return Box(**config["box"])


def points(config: Mapping[str, Any]) -> list[ScenePoint]:
    """Every scene point of the rows the config selects, in grid order, without repeats."""
    rows = config["rows"]
    base = box(config)
    out: dict[str, ScenePoint] = {}
    for row in config["grid"]:
        if rows != "all" and row["id"] not in rows:
            continue
        subset = {} if rows == "all" else rows[row["id"]]
        for n_paper in subset.get("N", row["N"]):
            for gamma in subset.get("gamma", row["gamma"]):
                p = ScenePoint(row=row["id"], regime=row["regime"], theta=float(row["theta"]),
                               n_paper=int(n_paper), n=scale_paper_n(int(n_paper), base),
                               gamma=float(gamma), lambda_over_d=float(row["lambda_over_d"]))
                out.setdefault(p.name, p)
    return list(out.values())


def ranks(config: Mapping[str, Any], point: ScenePoint) -> int:
    """MPI ranks for a scene: one per ``beads_per_rank`` beads, at most ``max_ranks``."""
    par = config["parallel"]
    return max(1, min(par["max_ranks"], math.ceil(point.n / par["beads_per_rank"])))


def scene(config: Mapping[str, Any], point: ScenePoint, mpi_ranks: int = 1) -> Scene:
    """The Scene of ``point`` under ``config`` (raises SceneError on a bad value)."""
    return Scene(
        material=Material(**config["material"]),
        box=box(config),
        bed=Bed(lambda_over_d=point.lambda_over_d, coverage=config["bed"]["coverage"]),
        theta_deg=point.theta,
        n_particles=point.n,
        vibration=Vibration(gamma=point.gamma, frequency=config["vibration"]["frequency"]),
        timing=Timing(**config["timing"]),
        seed=int(config["seed"]),
        mpi_ranks=mpi_ranks,
        neighbor_skin_over_d=config["parallel"]["neighbor_skin_over_d"],
    )


def scene_params(config: Mapping[str, Any], point: ScenePoint) -> dict[str, Any]:
    """The physical parameters of ``point`` as plain data (what a simulate rule depends on)."""
    data = scene(config, point).to_dict()
    data.pop("mpi_ranks")  # how a scene is run is not what it is
    return data
