# A tiny finished study with every kind of intermediate file: for the healing tests only.
fidelity: smoke
timing:
  dt: 1.0e-4
  settle_time: 0.1
  tilt_time: 0.05
  segment_time: 0.098
  max_time: 0.196
  average_time: 0.098
  launch_time: 0.1
steady: {window: 0.098}
grid:
  - {id: t24, regime: gravity, lambda_over_d: 3, theta: 24, N: [12500], gamma: [0]}
  - {id: t20, regime: vibration, lambda_over_d: 3, theta: 20, N: [12500], gamma: [4.26]}
rows: all
hstop:
  grid:
    - {id: hs, lambda_over_d: 3, theta: [28], gamma: [0]}
  rows: all
  h_max_over_d: 5
  h_min_over_d: 1.5
  max_probes: 2
  probe_time: 0.196
  window: 0.098
  observation_time: 0.098
phase:
  theta_c: 22.3
  h_over_d: [4]
  protocols: {rest: [20]}
  max_probes: 2
  seeds: [1]
