# Nominal vehicle of the paper: Table I (mechanics), section IV (sensors and actuator).
# Every number carries its unit; the tool converts to SI on load.
chassis:
  mass: 0.5 kg                  # m_b, Table I
  inertia: 0.0029 kg*m^2        # I_b about the wheel axis, Table I
  com_distance: 0.06 m          # l, axle to centre of mass, Table I
  ground_angle: 90 deg          # |theta| at which the chassis touches the ground (fallen)
wheel:
  radius: 32 mm                 # r_w, Table I
  mass: 0.064 kg                # m_w, each wheel, Table I
  inertia: 2.787e-5 kg*m^2      # I_w, each wheel about its axis, Table I
  ground_damping: 0.01 N*m*s/rad  # b_w, wheel-ground contact damping, Table I
environment:
  gravity: 9.81 m/s^2
actuator:                       # section IV-D
  motors: 2
  gear_ratio: 34                # 1:34 gearbox between motor shaft and wheel
  time_constant: 5 ms           # torque modulator, eq 39
  max_torque_per_motor: 8.5e-3 kgf*m   # after the gearbox
  max_wheel_speed: 110 rpm      # at the gearbox output
encoder:                        # section IV-A, on each motor shaft
  pulses_per_rev: 12
  edges_per_pulse: 4            # quadrature: both edges of both channels, eq 30
imu:
  distance_from_axle: 0.06 m    # along the chassis axis; the paper's Fig 18 puts it on the chassis
gyro:                           # section IV-B, MPU6050 y axis
  full_scale: 250 deg/s
  sensitivity: 131 LSB/(deg/s)
  noise_density: 0.005 deg/s/Hz^0.5
  natural_frequency: 27 kHz     # mass-spring mode, eq 34
  damping_ratio: 0.7071         # Butterworth assumption of the paper
  bias: 0 deg/s
accelerometer:                  # section IV-C, x and z axes
  full_scale: 2 g0
  sensitivity: 16384 LSB/g0
  noise_density: 400 ug0/Hz^0.5
  sample_rate: 1 kHz
  bias: 0 g0
