# Eq. 1 at Gamma = 0 on three beds with the step-down protocol (the quick preset's chains)
study: eq1x3
seeds: [1, 2, 3]
hstop:
  grid:
    - {id: flowrule, lambda_over_d: 3, theta: [21, 22, 23, 24, 25, 26, 28], gamma: [0]}
