study: mine
fidelity: smoke
grid:
  - {id: mine, regime: gravity, lambda_over_d: 3, theta: 25, N: [12500], gamma: [0, 0.1]}
