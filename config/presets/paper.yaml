# paper: Table 2 verbatim for a cluster. The paper's 20d x 100d base and N, its time step
# (~1e-6 s, an exact divisor of the 24.5 ms period), every row.
box: {lx_over_d: 20, ly_over_d: 100}
timing:
  dt: 1.0e-6
  settle_time: 0.5
  tilt_time: 0.2
  segment_time: 0.49
  max_time: 20.0
  average_time: 2.0
  samples_per_period: 4
  contact_samples_per_period: 1
  launch_theta: 30.0   # gravity scenes and h_stop probes flow at 30 deg first, then tilt down
  launch_time: 0.5
profiles: {bin_width_over_d: 0.5}
parallel: {beads_per_rank: 5000, max_ranks: 64}
rows: all
hstop:
  rows: all
  h_max_over_d: 40
  h_min_over_d: 1.5
  tolerance_over_d: 0.5
  max_probes: 12
  probe_time: 10.0
  observation_time: 19.6   # 800 tau: four times quick's (docs/explanation/hstop.md)
  window: 1.0
