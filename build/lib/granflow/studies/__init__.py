"""Layer 6, studies of the pipeline itself: the one-knob ablation and the convergence study."""
