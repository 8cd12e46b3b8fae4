"""Layer 5, analysis: the paper's laws, their fits on the sweep and the fit table."""
