"""Layer 1, the model: config -> material, contact law, Scene, rough bed, vibrated floor, sweep, cost."""
