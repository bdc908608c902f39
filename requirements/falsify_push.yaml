# yaml-language-server: $schema=../verifier/requirements/schema.json
# Falsification of push recovery during the paper's sine run (§II with §VII, Fig 17).
#
# push_recovery.yaml bisects one parameter, the force of a 0.1 s push at rest. A push can
# also come at any moment of the sine run, when the vehicle is already moving and the
# motors already turning: `verify falsify requirements/falsify_push.yaml` searches force,
# duration and time together for a push that makes the vehicle fall or the gearbox exceed
# 110 rpm. The range is that of an impulsive nudge by hand: up to 5 N (a little above the
# paper's "about 4 N" capability), 20-100 ms (short against the closed-loop time constants
# of 0.1-0.26 s, as in push_recovery.yaml), any time from 1 s to 29 s (the vehicle has at
# least 1 s to react before the end of the run). `verify` alone checks the nominal push
# below (2 N, 50 ms at 5 s).
id: falsify_push
title: Push during the sine run (falsification)
source: paper §II, §VII Fig 17
description: >-
  The vehicle tracks the 0.5 m / 15 s sine of §II with the LQG controller (sensor models
  and noise included) and receives one rectangular push at the chassis centre of mass. It
  must not fall and must keep the gearbox output speed within 110 rpm. The falsify block
  searches the push for a counterexample.
scenario:
  duration: 30 s
  step: 1 ms
  scheme: gauss-seidel
  seed: 1
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
  push: {time: 5 s, force: 2 N, duration: 50 ms}
falsify:
  vary:
    push.force: [0 N, 5 N]
    push.duration: [20 ms, 100 ms]
    push.time: [1 s, 29 s]
  requirements: [wheel-speed, upright]
  budget: 300
requirements:
  - id: upright
    text: The vehicle remains stable (does not fall) along the entire path.
    source: paper §II
    no_event: {signal: plant.fallen}
  - id: wheel-speed
    text: The angular velocity at the gearbox output (the wheel relative to the chassis) does not exceed 110 rpm.
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
