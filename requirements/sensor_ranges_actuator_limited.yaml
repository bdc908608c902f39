# yaml-language-server: $schema=../verifier/requirements/schema.json
# Section IV-B of the paper: the gyroscope range is chosen from Fig 8, the response of the
# nonlinear model with the full state feedback LQR of §V-B to a 10 N push at the centre of
# mass for 0.5 s, whose angular velocity peaks "close to 200°/s": the ±250°/s range of the
# MPU6050 "will not be saturated". The same experiment is run here: the controller FMU in
# full-state mode (fed the true state, as the LQR of Fig 8), the sensor models still
# running so that their raw output can be checked as well.
#
# This file keeps the real actuator: the 5 ms modulator and the 2 x 8.5e-3 kgf m = 0.167 N m
# torque limit of §IV-D, and the push as a force at the centre of mass. Under it the push
# moment (10 N x 0.06 m = 0.6 N m) exceeds what the wheels can answer and the vehicle falls,
# the gyroscope saturating on the way down: this requirement FAILS on our model, and the
# search reports the largest 0.5 s push that keeps the gyroscope in range. sensor_ranges.yaml
# runs the experiment under the conditions that reproduce the paper's Fig 8.
id: sensor_ranges_actuator_limited
title: Gyroscope range under the 10 N / 0.5 s push of Fig 8, with the real actuator limits
source: paper §IV-B, Fig 8
expect: fail
reason: >-
  Known deviation from the paper (docs/design-notes.md, "Fig 8"): with the real actuator the
  10 N / 0.5 s push is a 0.6 N m moment against 0.167 N m of wheel torque and the vehicle falls.
scenario:
  duration: 10 s
  step: 1 ms
  seed: 1
  setpoint: {kind: constant, value: 0 m}
  push: {time: 1 s, force: 10 N, duration: 0.5 s}
  parameters:
    controller.full_state: true
search:
  parameter: push.force
  from: 0 N
  to: 10 N
  resolution: 0.1 N
  minimum: 10 N
  requirements: [gyro-range, gyro-raw-not-saturated]
  text: Largest 0.5 s push at the centre of mass under which the gyroscope stays in range.
  source: paper §IV-B, Fig 8
requirements:
  - id: upright
    text: The vehicle does not fall under the push.
    source: paper §IV-B, Fig 8
    no_event: {signal: plant.fallen}
  - id: gyro-range
    text: The angular rate at the IMU stays inside the ±250°/s full scale of the gyroscope.
    source: paper §IV-B
    always: {signal: plant.imu_omega, abs: true, below: 250 deg/s}
  - id: gyro-raw-not-saturated
    text: >-
      The gyroscope's raw output never sits at its full-scale code, 250 °/s x 131 LSB/(°/s)
      = 32750 LSB, where the sensor model saturates.
    source: paper §IV-B
    always: {signal: sensors.gyro_raw, abs: true, below: 32749 LSB}
