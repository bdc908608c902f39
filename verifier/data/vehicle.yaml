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
# High-fidelity validation plant (PlantHiFi, docs/hifi_plant.md; the paper's Simscape stage of
# section VIII). The paper gives none of these numbers unless said: the others are typical of
# the parts (datasheet or handbook values) and are marked "assumed".
hifi:
  track_width: 0.16 m           # wheel contact points apart; assumed (paper silent)
  chassis_roll_inertia: 3.86e-3 kg*m^2  # about the forward axis through the COM; assumed: box of
                                # 0.16 m x 0.05 m x 0.259 m whose pitch inertia is Table I's I_b
  chassis_yaw_inertia: 1.17e-3 kg*m^2   # about the chassis axis through the COM; same box
  wheel_diametral_inertia: 1.39e-5 kg*m^2  # thin disc: I_w / 2 (Table I's I_w)
  mu_static: 0.9                # rubber tyre on a dry hard floor, handbook-typical; assumed
  mu_dynamic: 0.7               # same source; assumed
  stribeck_velocity: 0.1 m/s    # assumed (typical rubber 0.01..0.1 m/s)
  slip_regularisation: 0.01 m/s # tanh(v/v_eps) regularisation of the sign of the slip; numerical
  supply_voltage: 6 V           # H-bridge supply; assumed (paper silent; 6 V versions of such
                                # 1:34 gearmotors are the common ones)
  back_emf_constant: 0.015320 V*s/rad  # k_e = k_t at the motor shaft: from the paper's 110 rpm
                                # no-load speed at the gearbox output, k_e = V / (34 * 110 rpm)
  winding_resistance: 37.49 ohm # R: the paper's 8.5e-3 kgf*m taken as the stall torque at the
                                # supply voltage, R = 34 k_t V / (8.5e-3 kgf*m)
  winding_inductance: 1.5 mH    # assumed, typical of small brushed DC motors (0.5..3 mH)
  current_limit: 1.2 A          # H-bridge continuous current (TB6612FNG datasheet); assumed
  rotor_inertia: 1.0e-7 kg*m^2  # motor rotor at the motor shaft; assumed, typical of 130-size motors
  gear_coulomb_friction: 1.5e-3 N*m  # at the gearbox output; assumed (about 2 % of the stall torque)
  gear_friction_velocity: 0.05 rad/s # tanh regularisation speed of the Coulomb friction; numerical
  backlash: 1 deg               # total angular play at the gearbox output; assumed, typical of
                                # spur gearboxes of this size (0.5..2 deg)
  gear_stiffness: 20 N*m/rad    # mesh stiffness at the output when in contact; assumed
  gear_damping: 0.02 N*m*s/rad  # mesh damping when in contact; assumed
  motor_spread: 0.03            # relative spread of k_t, k_e between the two motors (+/-); assumed
  ground_stiffness: 2.0e4 N/m   # vertical stiffness of one tyre-floor contact (PlantHiFi
                                # ground_compliance, off by default); assumed, typical of a 64 mm
                                # rubber wheel on a hard floor (1e4..5e4 N/m)
  ground_damping: 30 N*s/m      # vertical damping of one contact; assumed (damping ratio about
                                # 0.19 of the vehicle bouncing at 40 Hz on both contacts)
