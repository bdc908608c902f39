# yaml-language-server: $schema=../verifier/requirements/schema.json
# Section VI-C, Fig 15 of the paper: the LQR with the Kalman filter tracks a 1 m amplitude
# sine "respecting the imposed tolerances". Note that the setpoint's peak speed is
# 1 m * 2 pi / 15 s = 0.419 m/s, i.e. 0.419 / 0.032 rad/s = 125 rpm at the wheel, more than
# the 110 rpm limit of §IV-D. The verdicts are reported as they come out.
id: sine_tracking_1m
title: Sinusoidal position setpoint, 1 m amplitude, 15 s period
source: paper §VI-C, Fig 15
expect: fail
reason: >-
  Known deviation from the paper (docs/design-notes.md, "1 m sine"): on this plant the wheel
  torque saturates at 0.167 N m from about 1.8 s and the vehicle falls.
description: >-
  The requirements of §II applied to the 1 m amplitude sine of Fig 15: follow the setpoint
  with an amplitude of one metre and a period of 15 s, remaining stable along the entire path;
  the admitted tolerance is 1 s in time and ±10 cm in translation. The wheel speed limit
  of 110 rpm at the gearbox output is watched in every response of the paper (§IV-D).
scenario:
  duration: 30 s            # two periods
  step: 1 ms
  scheme: gauss-seidel
  seed: 1
  setpoint: {kind: sine, amplitude: 1 m, period: 15 s}
requirements:
  - id: tracking
    text: The vehicle follows the position setpoint within ±10 cm, with a time tolerance of 1 s.
    source: paper §II
    tracks: {signal: plant.x_t, reference: scenario.x_ref, tolerance: 10 cm, lag: 1 s}
  - id: upright
    text: The vehicle remains stable (does not fall) along the entire path.
    source: paper §II
    no_event: {signal: plant.fallen}
  - id: wheel-speed
    text: The angular velocity at the gearbox output (the wheel relative to the chassis) does not exceed 110 rpm.
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
