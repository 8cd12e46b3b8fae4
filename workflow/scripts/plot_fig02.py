"""Snakemake adapter: Fig. 2 from a scene's last kept atom snapshot
(granflow.present.figures.particles)."""

from pathlib import Path

from granflow.core import joblog
from granflow.present import snapshots
from granflow.present.figures import particles

log = joblog.start(snakemake.log[0])

run = Path(snakemake.input.manifest).parent
scene = str(Path(*run.parent.parts[run.parent.parts.index("scenes") + 1:]))
snap = snapshots.last_snapshot(run)
paths = particles.fig02(snap, snakemake.output.png, title=scene)
print("wrote", ", ".join(map(str, paths)), "from", scene, "timestep", snap.timestep)
