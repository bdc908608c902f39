"""Controller FMU: spec.py (variables, gains from the design) and model.c (discrete LQG)."""
