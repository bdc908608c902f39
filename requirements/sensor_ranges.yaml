# yaml-language-server: $schema=../verifier/requirements/schema.json
# Section IV-B of the paper: the gyroscope range is chosen from Fig 8, the response of the
# nonlinear model with the full state feedback LQR of §V-B to a 10 N push at the centre of
# mass for 0.5 s, whose angular velocity peaks "close to 200°/s", so the ±250°/s range of the
# MPU6050 "will not be saturated".
#
# Conditions of Fig 8. The paper sizes the gyroscope before it introduces the actuator model
# (§IV-D), and models every perturbation as a torque T_d at the pivot (eq 13). Run that way,
# with the pivot torque T_d = F l (plant.push_model = 1), no torque limit and an ideal torque
# modulator, our plant peaks at about 193°/s, matching Fig 8's "close to 200°/s". With the
# real actuator (0.167 N m, 5 ms) the same push makes the vehicle fall: see
# sensor_ranges_actuator_limited.yaml.
id: sensor_ranges
title: Gyroscope range under the 10 N / 0.5 s push of Fig 8 (conditions of the paper)
source: paper §IV-B, Fig 8
scenario:
  duration: 6 s
  step: 1 ms
  seed: 1
  setpoint: {kind: constant, value: 0 m}
  push: {time: 1 s, force: 10 N, duration: 0.5 s}
  parameters:
    controller.full_state: true   # the LQR of Fig 8 is fed the true state
    plant.push_model: 1           # pivot torque T_d = F l, eq 13
    plant.torque_max: 100 N*m     # no actuator limit before §IV-D
    plant.tau_m: 0 s              # ideal torque modulator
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
