"""Layer 4, runs: the segmented simulation, the steady-state controller and the probe chains."""
