# smoke: every rule once, in minutes. An 8d x 8d base, coarse dt, short runs: numbers from
# this preset check the plumbing, not the physics.
box: {lx_over_d: 8, ly_over_d: 8}
timing:
  dt: 1.0e-4
  settle_time: 0.3
  tilt_time: 0.1
  segment_time: 0.245
  max_time: 0.98
  average_time: 0.245
  samples_per_period: 4
  contact_samples_per_period: 1
  launch_theta: 30.0   # gravity scenes and h_stop probes flow at 30 deg first, then tilt down
  launch_time: 0.5
# two steady windows fit in max_time (0.98 s), or no smoke scene could be called steady
steady: {window: 0.245}
profiles: {bin_width_over_d: 1.0}
parallel: {beads_per_rank: 3000, max_ranks: 1}
rows:
  g28a: {N: [37500], gamma: [0]}
  v20: {N: [62500], gamma: [4.26]}
hstop:
  rows: {flowrule: {theta: [28], gamma: [0]}}
  h_max_over_d: 8
  h_min_over_d: 1.5
  tolerance_over_d: 1.0
  max_probes: 4
  probe_time: 0.98
  window: 0.245
  observation_time: 0.49   # two segments: the plumbing of the step-down chain, not h_stop
  step_over_d: 1.0
