# yaml-language-server: $schema=../../verifier/requirements/schema.json
# Section VII, Fig 17 of the paper: "The maximum stabilizable thrust force is about 4N",
# for "impulsive thrust forces on the vehicle center of mass".
#
# Pulse duration: 0.1 s. The paper does not give the duration of the Fig 17 pulses. It calls
# them "impulsive", unlike the pushes of Fig 8 (§IV-B) and Fig 10 (§V-B), which it describes
# as "10 N ... for 0.5 s"; an impulsive push is short against the closed-loop dynamics, whose
# fastest mechanical modes (LQR poles -10.6 and -3.9 1/s, §V-B) have time constants of
# 0.1-0.26 s, so the pulse is 0.1 s, a rectangle at the centre of mass. The duration matters:
# with the same requirements this model survives at most 5.08 N for 0.1 s, 2.97 N for 0.2 s
# and 1.80 N for 0.5 s (searches at 0.1 N resolution, nominal vehicle and design, seed 1; in
# all three the first requirement to fail is the 110 rpm limit at the gearbox output). So the
# paper's "about 4 N" is only comparable for a short pulse; a 0.5 s, 4 N push makes the
# vehicle fall.
id: push_recovery_hifi
title: Recovery from a push at the centre of mass, on the high-fidelity plant
source: paper §VII, Fig 17; validation stage of §VIII
description: >-
  The vehicle stands at rest with the LQG controller (sensor models and noise included) and
  a zero position setpoint; at t = 1 s a horizontal force pulse of 0.1 s acts at the chassis
  centre of mass. The vehicle must not fall, bring the tilt back inside ±2° within 4 s of the
  push and keep it there, and keep the wheel speed within 110 rpm. The search finds the
  largest force it survives and compares it with the paper's 4 N.
system: hifi              # PlantHiFi in place of Plant (docs/hifi_plant.md)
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
