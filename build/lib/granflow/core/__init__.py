"""Layer 0: what every layer uses -- the paper's numbers, errors, provenance and atomic writes."""
