"""Layer 3, reduction: dumps -> coarse-grained profiles -> the sweep dataset; scaling variables.

Below the run layer because a run reduces its segments as it goes (the raw dumps are pruned).
"""
