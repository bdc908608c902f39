# yaml-language-server: $schema=../../verifier/requirements/schema.json
# requirements/push_recovery.yaml (the same scenario, checks, sweep and search) on the high-fidelity
# validation plant PlantHiFi in place of Plant: the paper's validation stage (section VIII),
# docs/hifi_plant.md.
id: push_recovery_hifi
title: Recovery from a push at the centre of mass, on the high-fidelity plant
source: paper §VII, Fig 17; validation stage of §VIII
expect: fail
reason: >-
  Beyond the drivetrain (README, "High-fidelity validation plant"): a 4 N push drives the
  gearbox to 98 rpm on Plant, where the voltage-driven motors of PlantHiFi (110 rpm no-load)
  have 11 % of their torque left; the default design recovers 2.81 N on PlantHiFi, the best found
  (requirements/designs/validated.yaml) 2.97 N.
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
