"""Sensors FMU: spec.py (variables) and model.c (encoder eq 31, gyro eq 34, accelerometer)."""
