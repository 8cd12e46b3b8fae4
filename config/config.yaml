# granflow default sweep: the study of Gaudel & Kiesgen de Richter (2019), Table 2.
# Every key is documented in config/README.md. A preset (config/presets/<fidelity>.yaml)
# supplies the numerical knobs (box, timing, steady-state and h_stop tolerances, which rows
# run); any key set here or with --config overrides the preset.
fidelity: quick

material:            # glass beads, paper Section 2.1
  d: 0.006           # m
  density: 2500.0    # kg/m^3
  youngs_modulus: 5.0e+6   # Pa
  poisson_ratio: 0.45
  restitution: 0.6
  friction_pp: 0.5
  friction_pw: 0.5
  rolling_friction: 0.02

bed:
  coverage: 0.45     # projected area fraction of the bed spheres

vibration:
  frequency: 40.816326530612244   # Hz, one period = 24.5 ms (Fig. 13)

# Table 2, one entry per printed row (docs/reference/table2.md); within a row
# every N runs at every Gamma. N is given on the paper's 20d x 100d base and scaled to the
# preset's base at the same h/d. lambda_over_d = 3 is d/lambda = 1/3.
grid:
  - {id: g21a, regime: gravity, lambda_over_d: 3, theta: 21, N: [112500, 125000], gamma: [0, 0.021]}
  - {id: g21b, regime: gravity, lambda_over_d: 3, theta: 21, N: [137500, 150000], gamma: [0.21]}
  - {id: g22a, regime: gravity, lambda_over_d: 3, theta: 22, N: [37500, 50000], gamma: [0, 0.021, 0.043]}
  - {id: g22b, regime: gravity, lambda_over_d: 3, theta: 22, N: [75000, 112500], gamma: [0.13, 0.21]}
  - {id: g24a, regime: gravity, lambda_over_d: 3, theta: 24, N: [12500, 25000, 37500], gamma: [0, 0.021, 0.043]}
  - {id: g24b, regime: gravity, lambda_over_d: 3, theta: 24, N: [62500, 75000, 112500], gamma: [0.13, 0.21]}
  - {id: g28a, regime: gravity, lambda_over_d: 3, theta: 28, N: [5000, 12500, 37500], gamma: [0, 0.021, 0.043]}
  - {id: g28b, regime: gravity, lambda_over_d: 3, theta: 28, N: [62500, 87500, 112500], gamma: [0.13, 0.21]}
  - {id: g22r5, regime: gravity, lambda_over_d: 5, theta: 22, N: [87500], gamma: [0, 0.13]}
  - {id: v20, regime: vibration, lambda_over_d: 3, theta: 20, N: [37500, 62500, 112500], gamma: [2.13, 4.26, 6.40]}
  # not in Table 2: the Gamma = 0 control at theta = 20 deg (Section 3.3, must arrest)
  - {id: v20ctl, regime: vibration, lambda_over_d: 3, theta: 20, N: [62500], gamma: [0]}

# h_stop: deposits found by lowering h at fixed theta and Gamma (Section 3.1; not in Table 2).
# Fig. 3 needs h_stop(theta) at Gamma = 0 and 0.21; Fig. 6 needs h_stop(Gamma) at
# theta/theta_c = 1.05 (22 deg for the paper's theta_c = 20.92 deg, 23 deg for a fitted
# theta_c near 21.9 deg as at the quick fidelity).
hstop:
  grid:
    - {id: flowrule, lambda_over_d: 3, theta: [21, 22, 23, 24, 25, 26, 28, 30], gamma: [0, 0.21]}
    - {id: gammac, lambda_over_d: 3, theta: [22, 23], gamma: [0.021, 0.043, 0.13]}
    # where the 10d boundary of Fig. 1 measured crosses 22 deg (docs/explanation/phase.md): a chain whose
    # h_stop should be 10d if the diagram and the h_stop chains agree
    - {id: phase10d, lambda_over_d: 3, theta: [22], gamma: [0.12]}
