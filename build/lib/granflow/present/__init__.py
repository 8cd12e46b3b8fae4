"""Layer 7, presentation: figures, the Fig. 2 snapshot and VTK export, the report."""
