# yaml-language-server: $schema=../../verifier/requirements/schema.json
# requirements/push_recovery.yaml with the validated design (requirements/designs/validated.yaml)
# on Plant: `verify requirements/validated/` runs the design on both plants.
id: push_recovery_validated
title: Recovery from a push at the centre of mass, validated design
source: paper §VII, Fig 17
description: >-
  The vehicle stands at rest with the LQG controller (sensor models and noise included) and
  a zero position setpoint; at t = 1 s a horizontal force pulse of 0.1 s acts at the chassis
  centre of mass. The vehicle must not fall, bring the tilt back inside ±2° within 4 s of the
  push and keep it there, and keep the wheel speed within 110 rpm. The search finds the
  largest force it survives and compares it with the paper's 4 N.
design:                   # requirements/designs/validated.yaml (tests/test_hifi_system.py keeps them equal)
  x_max: [1 cm, 20 deg, 1.51 cm/s, 1 rpm]
  u_max: 0.0860382 N*m
  process_noise: [1e-10 m^2/s, 1.77828e-4 rad^2/s, 1e-2 m^2/s^3, 1 rad^2/s^3]
scenario:
  duration: 10 s
  step: 1 ms
  seed: 1
  setpoint: {kind: constant, value: 0 m}
  push: {time: 1 s, force: 4 N, duration: 0.1 s}
sweep:
  push.force: [1 N, 2 N, 3 N, 4 N]
search:
  parameter: push.force
  from: 0 N
  to: 20 N
  resolution: 0.1 N
  minimum: 4 N
  text: Largest push (0.1 s pulse at the centre of mass) the vehicle recovers from.
  source: paper §VII, Fig 17
requirements:
  - id: upright
    text: The vehicle does not fall.
    source: paper §VII, Fig 17
    no_event: {signal: plant.fallen}
  - id: tilt-settles
    text: After the push the tilt returns inside ±2° within 4 s and stays there.
    source: paper §VII, Fig 17
    settles: {signal: plant.theta, target: 0 deg, band: 2 deg, within: 4 s, from: 1.1 s}
  - id: wheel-speed
    text: The angular velocity at the gearbox output (the wheel relative to the chassis) does not exceed 110 rpm.
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
