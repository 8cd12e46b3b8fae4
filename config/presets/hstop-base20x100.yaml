# hstop-base20x100: a rung of the fidelity ladder (docs/explanation/ladder.md), cluster-sized. The h_stop
# chains of the quick preset (Eq. 1 at Gamma = 0 and 0.21, Gamma_c) on the paper's 20d x 100d
# base, 20 times quick's area (N scaled by area); no scene, so the flow laws are not fitted.
# Up to 16 MPI ranks per probe (capped by --cores). Everything else as quick.
box: {lx_over_d: 20, ly_over_d: 100}
# three realizations, as quick (the ladder runs each rung's beds as its own studies)
seeds: [1, 2, 3]
timing:
  dt: 1.0e-4
  settle_time: 0.5
  tilt_time: 0.2
  segment_time: 0.49
  max_time: 5.0
  average_time: 0.98
  samples_per_period: 4
  contact_samples_per_period: 1
  launch_theta: 30.0   # gravity scenes and h_stop probes flow at 30 deg first, then tilt down
  launch_time: 0.5
profiles: {bin_width_over_d: 0.5}
parallel: {beads_per_rank: 3000, max_ranks: 16}
rows: {}   # no scene: the h_stop chains of Eq. 1 and Gamma_c only
hstop:
  rows:
    # 21 and 25 deg: Eq. 1 has three parameters; at 26 and 28 deg even the lowest probe
    # (h ~ 1.6d) flows on the quick bed, so those two are upper bounds only
    flowrule: {theta: [21, 22, 23, 24, 25, 26, 28], gamma: [0, 0.21]}
    gammac: {theta: [22, 23], gamma: [0.021, 0.13]}
    phase10d: {theta: [22], gamma: [0.12]}   # Fig. 1's 10d boundary at 22 deg from flow, seed 1
  h_max_over_d: 20
  h_min_over_d: 0.5   # above the layer that fills the bed gaps: the lowest probe is h ~ 1.4d
  tolerance_over_d: 0.5
  max_probes: 14    # step_down: the entry's launched piles, the coarse cuts, the one-step cuts
  probe_time: 4.9     # a 20d pile launched at 30 deg still relaxes at 22 deg after 2.45 s
  window: 0.49
steady:
  window: 0.49
  drift_tolerance: 0.05   # 5 % between two 0.49 s windows: the paper states no number
