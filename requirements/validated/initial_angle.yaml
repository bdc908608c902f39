# yaml-language-server: $schema=../../verifier/requirements/schema.json
# requirements/initial_angle.yaml with the validated design (requirements/designs/validated.yaml)
# on Plant: `verify requirements/validated/` runs the design on both plants.
id: initial_angle_validated
title: Recovery from an initial tilt, validated design
source: paper §VII, Fig 16
description: >-
  The vehicle starts at rest, tilted by theta0, with the LQG controller (sensor models and
  noise included) and a zero position setpoint. It must not fall, bring the tilt back inside
  ±2° within 3 s and keep it there, and keep the wheel speed within the 110 rpm of §IV-D.
  The sweep checks theta0 = 0° ... 30°; the search finds the largest recoverable theta0 and
  compares it with the paper's 30°.
design:                   # requirements/designs/validated.yaml (tests/test_hifi_system.py keeps them equal)
  x_max: [1 cm, 20 deg, 1.51 cm/s, 1 rpm]
  u_max: 0.0860382 N*m
  process_noise: [1e-10 m^2/s, 1.77828e-4 rad^2/s, 1e-2 m^2/s^3, 1 rad^2/s^3]
scenario:
  duration: 10 s
  step: 1 ms
  seed: 1
  initial_state: {x_t: 0 m, theta: 30 deg, x_t_dot: 0 m/s, theta_dot: 0 deg/s}
  setpoint: {kind: constant, value: 0 m}
sweep:
  initial_state.theta: {from: 0 deg, to: 30 deg, step: 5 deg}
search:
  parameter: initial_state.theta
  from: 0 deg
  to: 60 deg
  resolution: 0.5 deg
  minimum: 30 deg
  text: Largest initial tilt from which the vehicle recovers (all requirements pass).
  source: paper §VII, Fig 16
requirements:
  - id: upright
    text: The vehicle does not fall.
    source: paper §VII, Fig 16
    no_event: {signal: plant.fallen}
  - id: tilt-settles
    text: The tilt returns inside ±2° within 3 s and stays there to the end of the run.
    source: paper §VII, Fig 16
    settles: {signal: plant.theta, target: 0 deg, band: 2 deg, within: 3 s}
  - id: wheel-speed
    text: The angular velocity at the gearbox output (the wheel relative to the chassis) does not exceed 110 rpm.
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
