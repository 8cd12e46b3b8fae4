# quick: the laptop default. A 10d x 10d base (N scaled by area, so h/d matches Table 2),
# dt = 5e-5 s (0.13 Rayleigh time, 1/15 of the Hertz contact time at 1 m/s), and a subset
# of Table 2 chosen to finish within the time budget on 2 cores.
box: {lx_over_d: 10, ly_over_d: 10}
timing:
  dt: 5.0e-5
  settle_time: 0.5
  tilt_time: 0.2
  segment_time: 0.49
  max_time: 6.0
  average_time: 1.0
  samples_per_period: 4
  contact_samples_per_period: 1
profiles: {bin_width_over_d: 0.5}
parallel: {beads_per_rank: 3000, max_ranks: 2}
rows:
  g24a: {}
  g28a: {}
  v20: {N: [62500], gamma: [2.13, 4.26, 6.40]}
  v20ctl: {}
hstop:
  rows:
    flowrule: {theta: [22, 24, 28], gamma: [0, 0.21]}
  h_max_over_d: 20
  h_min_over_d: 1.5
  tolerance_over_d: 0.5
  max_probes: 8
  probe_time: 2.94
  window: 0.49
