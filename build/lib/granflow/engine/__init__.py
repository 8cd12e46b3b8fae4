"""Layer 2, the engine: LIGGGHTS inputs, running LIGGGHTS, reading and checking its dumps, known-answer runs."""
