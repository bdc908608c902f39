"""Plant FMU: spec.py (variables) and model.c (eq 14 with modulator, RK4)."""
