"""Scenario FMU: spec.py (variables) and model.c (setpoint x_ref(t) and push pulse)."""
