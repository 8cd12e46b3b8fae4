"""Snakemake adapter: one scene of an ablation variant -> its profiles.nc (granflow.run.simulate,
granflow.run.reduction), in a run directory beside the output."""

from pathlib import Path

from granflow.core import joblog
from granflow.model.scene import Scene
from granflow.run.reduction import reduce_run
from granflow.run.simulate import simulate
from granflow.run.steady import controller_for

log = joblog.start(snakemake.log[0], die_with_job=True)

scene = Scene.from_dict({**snakemake.params.scene, "mpi_ranks": snakemake.threads})
out = Path(snakemake.output[0])
manifest = simulate(scene, out.parent / "run", controller=controller_for(snakemake.params.steady),
                    scene_name=snakemake.params.name, log=log)
reduce_run(out.parent / "run" / "manifest.json", out,
           bin_width_over_d=snakemake.params.bin_width_over_d,
           config_subset={"scene": snakemake.params.scene, "steady": snakemake.params.steady})
print(f"{out}: {'steady' if manifest['steady'] else 'NOT steady'} ({manifest['verdict']['reason']})")
