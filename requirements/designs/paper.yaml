# The paper's LQG design inputs (sections V-B and VI), the tool's defaults written out: the
# baseline of the design loop. `verify FILE... --design requirements/designs/paper.yaml`.
id: paper
description: >-
  Bryson limits of section V-B (0.01 m, 20 deg, 0.0151 m/s, 1 rpm; u_max as the paper used
  it), the Kalman process noise of the tool's default (README, design notes).
design:
  x_max: [0.01 m, 20 deg, 0.0151 m/s, 1 rpm]
  u_max: 0.0153 N*m
  process_noise: [1e-10 m^2/s, 1e-4 rad^2/s, 1e-2 m^2/s^3, 1 rad^2/s^3]
