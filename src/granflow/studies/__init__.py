"""Layer 6, studies of the pipeline itself: the one-knob ablation, the convergence study and the
mesh-bed geometry of the rejected neighbour-list lever (docs/mesh-bed.md)."""
