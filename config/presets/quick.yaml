# quick: the laptop default, sized to finish within an hour on 2 cores.
# A 10d x 10d base (N scaled by area, so h/d matches Table 2); dt = 1e-4 s requested
# (0.26 Rayleigh time, 1/8 of the Hertz contact time at 1 m/s; measured restitution 0.595
# instead of 0.600, see benchmarks/restitution_vs_dt.py); a subset of Table 2.
box: {lx_over_d: 10, ly_over_d: 10}
# three realizations of every scene and h_stop chain (own bed and pack each): one bed is one
# draw (h_stop(24 deg) spans 3.7-6.6d between beds); one draw: --config 'seeds=[1]'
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
parallel: {beads_per_rank: 3000, max_ranks: 2}
rows:
  g24a: {}
  g28a: {}
  v20: {N: [62500], gamma: [2.13, 4.26, 6.40]}
  v20ctl: {}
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
# Fig. 1 measured (`snakemake phase`, not in `all`): the vibration-driven boundary Gamma_a of a
# 10d pile below theta_c(10d), from rest at seven angles and from flow at three, two bed
# realizations (docs/explanation/phase.md). 22 deg is where the sweep's h_stop(theta, Gamma) chains cross 10d
phase:
  theta_c: 22.3      # where the sweep's Gamma = 0 h_stop chains cross 10d: 11.9d at 22, 5.4d at 23 deg
  h_over_d: [10]
  protocols: {rest: [16, 17, 18, 19, 20, 21, 22], flow: [17, 19, 22]}
  gamma_min: 0.03    # Gamma_a(16 deg) ~ 0.7 in a pilot chain: 4 bisections reach 25 %
  gamma_max: 1.6
  tolerance: 0.25
  max_probes: 8
  seeds: [1, 2]
