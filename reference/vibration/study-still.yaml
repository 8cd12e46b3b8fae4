# the vibration rows of the quick preset (theta = 20 deg, v20 at N = 62500 and the
# Gamma = 0 control v20ctl, as config/config.yaml) on three beds, the floor under the bed
# spheres still. A grid of its own, so the default h_stop chains do not run.
study: vib-still
fidelity: quick
seeds: [1, 2, 3]
vibration:
  floor: still
grid:
  - {id: v20, regime: vibration, lambda_over_d: 3, theta: 20, N: [37500, 62500, 112500], gamma: [2.13, 4.26, 6.40]}
  - {id: v20ctl, regime: vibration, lambda_over_d: 3, theta: 20, N: [62500], gamma: [0]}
rows:
  v20: {N: [62500], gamma: [2.13, 4.26, 6.40]}
  v20ctl: {}
