"""granwave: surface waves in a vertically vibrated 2-D granular layer (CGS units)."""
