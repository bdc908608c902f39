# yaml-language-server: $schema=../../verifier/requirements/schema.json
# requirements/sine_tracking.yaml (the same scenario, checks, sweep and search) on the high-fidelity
# validation plant PlantHiFi in place of Plant: the paper's validation stage (section VIII),
# docs/hifi_plant.md.
id: sine_tracking_hifi
title: Sinusoidal position setpoint, 0.5 m amplitude, 15 s period, on the high-fidelity plant
source: paper §II; validation stage of §VIII
expect: fail
reason: >-
  Beyond the drivetrain (README, "High-fidelity validation plant"): at the sine's peak speed
  of 0.209 m/s (62.5 rpm) Table I's ground damping alone takes 0.131 N m, while the two
  voltage-driven motors give 0.072 N m at that speed; the fastest steady speed is 0.155 m/s
  with no torque left to balance (scripts/hifi_limits.py). A linear LQG answers the sine with
  a sine, which needs about 0.16 m/s to stay within 10 cm: the vehicle saturates and falls.
description: >-
  The controller must let the vehicle follow a sinusoidal position setpoint with an
  amplitude of half a metre and a period of 15 s, remaining stable along the entire path;
  the admitted tolerance is 1 s in time and ±10 cm in translation. The wheel speed limit
  of 110 rpm at the gearbox output is watched in every response of the paper (§IV-D).
system: hifi              # PlantHiFi in place of Plant (docs/hifi_plant.md)
scenario:
  duration: 30 s            # two periods
  step: 1 ms
  scheme: gauss-seidel
  seed: 1
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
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
