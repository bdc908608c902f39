"""PlantHiFi FMU: spec.py (variables) and model.c (two-wheel 3-D vehicle, contact, motors)."""
