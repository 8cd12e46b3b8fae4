"""Snakemake adapter: run one scene through LIGGGHTS (granflow.simulate)."""

import sys
from pathlib import Path

from granflow.runs import controller_for
from granflow.scene import Scene
from granflow.simulate import simulate

log = open(snakemake.log[0], "a", buffering=1)
sys.stdout = sys.stderr = log

scene = Scene.from_dict({**snakemake.params.scene, "mpi_ranks": snakemake.threads})
run_dir = Path(snakemake.output[0]).parent
simulate(scene, run_dir, controller=controller_for(scene, snakemake.params.steady),
         scene_name=snakemake.params.name,
         log=lambda line: print(line, flush=True))
