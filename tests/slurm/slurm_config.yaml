# The SLURM test's sweep (tests/slurm/run_slurm_smoke.sh): the smoke preset cut to two tiny
# scenes that LIGGGHTS runs in seconds, one on 1 rank (N = 200) and one on 2 MPI ranks
# (N = 400, beads_per_rank 300), so both kinds of SLURM job are submitted.
fidelity: smoke
timing:
  dt: 1.0e-4
  settle_time: 0.1
  tilt_time: 0.05
  segment_time: 0.098
  max_time: 0.196
  average_time: 0.098
steady: {window: 0.098}   # two windows in max_time, as the config requires
parallel: {beads_per_rank: 300, max_ranks: 2}
grid:
  - {id: t24, regime: gravity, lambda_over_d: 3, theta: 24, N: [12500], gamma: [0]}
  - {id: t28, regime: gravity, lambda_over_d: 3, theta: 28, N: [6250], gamma: [0]}
rows: all
hstop: {rows: all}   # no h_stop grid here: the preset's rows name none
