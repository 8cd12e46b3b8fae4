# A two-scene sweep that LIGGGHTS runs in seconds: for the workflow tests only.
fidelity: smoke
timing:
  dt: 1.0e-4
  settle_time: 0.1
  tilt_time: 0.05
  segment_time: 0.098
  max_time: 0.196
  average_time: 0.098
steady: {window: 0.098}   # two windows in max_time, as the config requires
grid:
  - {id: t24, regime: gravity, lambda_over_d: 3, theta: 24, N: [12500], gamma: [0]}
  - {id: t20, regime: vibration, lambda_over_d: 3, theta: 20, N: [12500], gamma: [4.26]}
rows: all
hstop: {rows: all}   # no h_stop grid here: the preset's rows name none
