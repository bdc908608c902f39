"""PlantHiFi FMU: the high-fidelity validation plant (docs/hifi_plant.md).

It drops into the closed loop in place of ``Plant`` (same inputs, the same outputs and the
same parameter names where the physics is shared) and adds: yaw and planar position, two
wheels with their own angles and motors, wheel-ground friction with slip and a normal force
from the dynamics, DC motor electrics with a current limit, gearbox Coulomb friction and
backlash with the rotor as its own body, and the encoders per motor. Every effect is switched
by a parameter (``slip``, ``dc_motor``, ``rotor_inertia``, ``gear_coulomb``, ``backlash``,
``ground_compliance``,
``motor1_scale``/``motor2_scale``), so each can be studied alone; all off reduces it to
``Plant`` (tests/test_fmu_plant_hifi.py). Start values: Table I and section IV of the
vehicle file, the ``hifi:`` section for the rest.
"""

from __future__ import annotations

from verifier.fmubuild.spec import InternalField, ModelSpec, local, output, param, real_input
from verifier.vehicle import hifi_parameters

#: C-side hard bound of RK4 sub-steps in one fmi2DoStep (model.c HIFI_MAX_SUBSTEPS)
MAX_SUBSTEPS = 100000

STATES = ("x_t", "pos_x", "pos_y", "heading", "theta", "wheel_angle_1", "wheel_angle_2",
          "rotor_angle_1", "rotor_angle_2", "x_t_dot", "yaw_rate", "theta_dot",
          "wheel_speed_1", "wheel_speed_2", "rotor_speed_1", "rotor_speed_2",
          "T_m1", "T_m2", "motor_current_1", "motor_current_2", "axle_height",
          "axle_vertical_speed")


def spec(vehicle, design=None) -> ModelSpec:
    v = vehicle
    hf = hifi_parameters(v)
    dyn = ("theta", "x_t_dot", "yaw_rate", "theta_dot", "wheel_speed_1", "wheel_speed_2",
           "rotor_speed_1", "rotor_speed_2", "T_m1", "T_m2", "motor_current_1",
           "motor_current_2", "rotor_angle_1", "rotor_angle_2", "wheel_angle_1",
           "wheel_angle_2", "axle_height", "axle_vertical_speed")
    init = ("theta0", "x_t_dot0", "theta_dot0", "yaw_rate0", "T_m0", "m_b", "I_b", "l", "r_w",
            "m_w", "I_w", "b_w", "g", "torque_max", "track_width", "I_roll", "I_yaw", "I_wd",
            "slip", "mu_static", "mu_dynamic", "v_stribeck", "v_reg", "dc_motor",
            "supply_voltage", "k_e", "resistance", "current_limit", "rotor_inertia",
            "gear_ratio", "gear_coulomb", "gear_friction_velocity", "backlash",
            "gear_stiffness", "gear_damping", "motor1_scale", "motor2_scale", "rig",
            "push_model", "ground_contact", "ground_angle", "ground_compliance",
            "ground_stiffness", "ground_damping", "ground_z0")
    per_wheel = []
    for i in (1, 2):
        side = "right" if i == 1 else "left"
        per_wheel += [
            output(f"wheel_angle_{i}", "rad", f"Angle of wheel {i} ({side}) about its axle",
                   depends=(f"wheel_angle_{i}",), initial_depends=()),
            output(f"wheel_speed_{i}", "rad/s", f"Speed of wheel {i} ({side})",
                   depends=(f"wheel_speed_{i}", "x_t_dot", "yaw_rate"), initial_depends=init),
            output(f"motor_angle_{i}", "rad",
                   f"Motor-shaft angle of motor {i} relative to the chassis (its encoder)",
                   depends=(f"wheel_angle_{i}", f"rotor_angle_{i}", "theta"),
                   initial_depends=init),
            output(f"motor_current_{i}", "A", f"Winding current of motor {i} (0: ideal torque)",
                   depends=(f"motor_current_{i}",), initial_depends=init),
            output(f"wheel_torque_{i}", "N.m", f"Torque the gearbox {i} applies to its wheel",
                   depends=dyn, initial_depends=init),
            output(f"normal_force_{i}", "N", f"Ground normal force on wheel {i}",
                   depends=dyn, initial_depends=init),
            output(f"traction_{i}", "N",
                   f"Ground friction force on wheel {i} along the heading (the constraint "
                   "force when slip = false)",
                   depends=dyn, initial_depends=init),
            output(f"slip_velocity_{i}", "m/s",
                   f"Velocity of the contact point of wheel {i} along the heading (0 without "
                   "slip)", depends=dyn, initial_depends=init),
            output(f"friction_use_{i}", "1",
                   f"|traction_{i}| / (mu_static normal_force_{i}): 1 is the static limit",
                   depends=dyn, initial_depends=init),
        ]
    variables = (
        # -- inputs (as Plant) ------------------------------------------------------------
        real_input("torque_cmd", 0.0, "N.m",
                   "Total wheel torque command T_w* of both motors, split equally between them"),
        real_input("push_force", 0.0, "N",
                   "Horizontal push F on the chassis along the heading (see push_model)"),
        # -- parameters shared with Plant ---------------------------------------------------
        param("m_b", v.m_b, "kg", "Chassis mass (Table I)", gt=0.0),
        param("I_b", v.I_b, "kg.m2", "Chassis pitch inertia about its centre of mass (Table I)",
              min=0.0),
        param("l", v.l, "m", "Axle to chassis centre of mass (Table I)", gt=0.0),
        param("r_w", v.r_w, "m", "Wheel radius (Table I)", gt=0.0),
        param("m_w", v.m_w, "kg", "Mass of one wheel (Table I)", min=0.0),
        param("I_w", v.I_w, "kg.m2", "Inertia of one wheel about its axle (Table I)", min=0.0),
        param("b_w", v.b_w, "N.m.s/rad",
              "Wheel-ground damping per wheel on the wheel's absolute speed (Table I, eq 10)",
              min=0.0),
        param("g", v.g, "m/s2", "Gravity"),
        param("gear_ratio", v.gear_ratio, "1", "Motor revolutions per wheel revolution (1:34)"),
        param("tau_m", v.tau_m, "s",
              "Torque modulator time constant (eq 39) of the ideal actuator (dc_motor = false); "
              "0 applies the command at once", min=0.0),
        param("torque_max", v.torque_max, "N.m",
              "Ideal actuator: saturation of the total wheel torque (each motor half of it)",
              min=0.0),
        param("imu_distance", v.imu_distance, "m", "IMU distance from the axle along the chassis"),
        param("ground_angle", v.ground_angle, "rad",
              "|theta| at which the chassis touches the ground", gt=0.0),
        param("ground_contact", True, None,
              "true: the chassis stops on the ground at |theta| = ground_angle and 'fallen' "
              "latches; false: no ground"),
        param("push_model", 0, None,
              "0 = horizontal force at the centre of mass; 1 = pivot torque F l (eq 13)",
              min=0, max=1),
        param("max_step", 1e-4, "s",
              f"Largest internal RK4 step; a doStep of h uses ceil(h/max_step) equal steps, at "
              f"most {MAX_SUBSTEPS} (else fmi2Error)", gt=0.0),
        # -- geometry and inertia beyond Table I ------------------------------------------
        param("track_width", hf.track_width, "m", "Distance of the two wheel contact points",
              gt=0.0),
        param("I_roll", hf.I_roll, "kg.m2",
              "Chassis inertia about its forward axis through the centre of mass", min=0.0),
        param("I_yaw", hf.I_yaw, "kg.m2",
              "Chassis inertia about its own (upright) axis through the centre of mass", min=0.0),
        param("I_wd", hf.I_wd, "kg.m2", "Wheel inertia about a diameter", min=0.0),
        # -- wheel-ground contact ---------------------------------------------------------
        param("slip", True, None,
              "true: friction law with slip per wheel; false: rolling without slip (the "
              "traction is the constraint force)"),
        param("mu_static", hf.mu_static, "1", "Static friction coefficient", min=0.0),
        param("mu_dynamic", hf.mu_dynamic, "1", "Dynamic (sliding) friction coefficient",
              min=0.0),
        param("v_stribeck", hf.v_stribeck, "m/s", "Stribeck velocity", min=0.0),
        param("v_reg", hf.v_reg, "m/s", "Regularisation velocity of the friction sign (tanh)",
              min=0.0),
        param("ground_compliance", False, None,
              "true: the axle height is a degree of freedom on a spring-damper per wheel "
              "contact (ground_stiffness, ground_damping); false: a rigid ground"),
        param("ground_stiffness", hf.ground_stiffness, "N/m",
              "Vertical stiffness of one wheel-ground contact (tyre and floor)", min=0.0),
        param("ground_damping", hf.ground_damping, "N.s/m",
              "Vertical damping of one wheel-ground contact", min=0.0),
        param("ground_z0", 0.0, "m",
              "Initial axle height above its static sinking (ground_compliance)"),
        # -- motors -----------------------------------------------------------------------
        param("dc_motor", True, None,
              "true: DC motor electrics (H-bridge voltage from the command, back-EMF, current "
              "limit); false: the ideal torque modulator of eq 39 with saturation"),
        param("supply_voltage", hf.supply_voltage, "V", "H-bridge supply voltage", min=0.0),
        param("k_e", hf.k_e, "V.s/rad",
              "Back-EMF constant = torque constant (N.m/A) at the motor shaft, nominal", min=0.0),
        param("resistance", hf.resistance, "Ohm", "Winding resistance", min=0.0),
        param("inductance", hf.inductance, "H",
              "Winding inductance (0: the current follows the voltage at once)", min=0.0),
        param("current_limit", hf.current_limit, "A", "H-bridge current limit", min=0.0),
        param("motor1_scale", 1.0 + hf.motor_spread, "1",
              "Motor 1 (right): torque and back-EMF constants (or ideal torque) relative to "
              "nominal", min=0.0),
        param("motor2_scale", 1.0 - hf.motor_spread, "1", "Motor 2 (left): as motor1_scale",
              min=0.0),
        param("rotor_inertia", hf.rotor_inertia, "kg.m2",
              "Rotor inertia at the motor shaft (0: none); seen as gear_ratio^2 times it at the "
              "output", min=0.0),
        param("gear_coulomb", hf.gear_coulomb, "N.m",
              "Gearbox Coulomb friction at the output (0: none)", min=0.0),
        param("gear_friction_velocity", hf.gear_friction_velocity, "rad/s",
              "Regularisation speed of the Coulomb friction (tanh)", min=0.0),
        param("backlash", hf.backlash, "rad",
              "Total play at the gearbox output (0: rigid gearbox); needs rotor_inertia > 0",
              min=0.0),
        param("gear_stiffness", hf.gear_stiffness, "N.m/rad", "Mesh stiffness when in contact",
              min=0.0),
        param("gear_damping", hf.gear_damping, "N.m.s/rad", "Mesh damping when in contact",
              min=0.0),
        param("rig", 0, None,
              "0 = on the ground; test bench with the chassis held: 1 = wheels free in the air "
              "(no-load), 2 = wheels blocked (stall)", min=0, max=2),
        # -- initial state ----------------------------------------------------------------
        param("x_t0", 0.0, "m", "Initial travelled distance x_t(t0)"),
        param("theta0", 0.0, "rad", "Initial tilt theta(t0)"),
        param("x_t_dot0", 0.0, "m/s", "Initial speed"),
        param("theta_dot0", 0.0, "rad/s", "Initial tilt rate"),
        param("yaw_rate0", 0.0, "rad/s", "Initial yaw rate"),
        param("T_m0", 0.0, "N.m", "Initial total modulator torque (half per motor)"),
        # -- outputs as Plant -------------------------------------------------------------
        output("x_t", "m", "Distance travelled by the axle centre along the heading",
               depends=("x_t",), initial_depends=("x_t0",)),
        output("theta", "rad", "Tilt of the chassis from the vertical",
               depends=("theta",), initial_depends=("theta0", "ground_contact", "ground_angle")),
        output("x_t_dot", "m/s", "Speed of the axle centre along the heading",
               depends=("x_t_dot",), initial_depends=("x_t_dot0", "rig")),
        output("theta_dot", "rad/s", "Tilt rate",
               depends=("theta_dot",),
               initial_depends=("theta0", "theta_dot0", "ground_contact", "ground_angle", "rig")),
        output("wheel_angle", "rad", "Mean of the two wheel angles",
               depends=("wheel_angle_1", "wheel_angle_2"), initial_depends=init + ("x_t0",)),
        output("wheel_speed", "rad/s", "Mean of the two wheel speeds",
               depends=dyn, initial_depends=init),
        output("wheel_speed_rpm", "rpm", "Mean wheel speed in revolutions per minute",
               depends=dyn, initial_depends=init),
        output("motor_angle", "rad",
               "Mean of the two motor-shaft angles relative to the chassis (eq 63 averages the "
               "encoders)", depends=dyn + ("wheel_angle_1", "wheel_angle_2"),
               initial_depends=init + ("x_t0",)),
        output("motor_speed", "rad/s", "Mean of the two motor-shaft speeds",
               depends=dyn, initial_depends=init),
        output("gearbox_speed_rpm", "rpm",
               "Largest |gearbox output speed| of the two, relative to the chassis, signed (the "
               "motors' 110 rpm limit of section IV-D applies there)",
               depends=dyn, initial_depends=init),
        output("torque", "N.m", "Total torque the gearboxes apply to the wheels",
               depends=dyn, initial_depends=init),
        output("imu_omega", "rad/s", "Pitch rate at the IMU (gyro axis along the axle)",
               depends=("theta_dot",), initial_depends=init),
        output("imu_ax", "m/s2", "Specific force at the IMU along the chassis forward axis",
               depends=dyn, initial_depends=init + ("imu_distance",)),
        output("imu_az", "m/s2", "Specific force at the IMU along the chassis axis",
               depends=dyn, initial_depends=init + ("imu_distance",)),
        output("fallen", None, "Latched once |theta| >= ground_angle while ground_contact",
               type="Boolean", depends=("theta",),
               initial_depends=("theta0", "ground_angle", "ground_contact")),
        # -- outputs beyond Plant ---------------------------------------------------------
        output("pos_x", "m", "Planar position of the axle centre, x", depends=("pos_x",),
               initial_depends=()),
        output("pos_y", "m", "Planar position of the axle centre, y", depends=("pos_y",),
               initial_depends=()),
        output("heading", "rad", "Heading (yaw) angle", depends=("heading",), initial_depends=()),
        output("yaw_rate", "rad/s", "Yaw rate", depends=("yaw_rate",),
               initial_depends=("yaw_rate0", "rig")),
        *per_wheel,
        output("axle_height", "m",
               "Axle height above its unloaded-ground value r_w (negative: the ground and tyres "
               "are compressed; 0 without ground_compliance)", depends=("axle_height",),
               initial_depends=init),
        output("axle_vertical_speed", "m/s", "d axle_height / dt",
               depends=("axle_vertical_speed",), initial_depends=init),
        # -- internal states --------------------------------------------------------------
        local("rotor_angle_1", "rad", "Rotor 1 angle relative to the chassis, at the output "
              "(gearbox side); follows the wheel when backlash = 0", initial_depends=init),
        local("rotor_angle_2", "rad", "Rotor 2 angle, as rotor_angle_1", initial_depends=init),
        local("rotor_speed_1", "rad/s", "Rotor 1 speed relative to the chassis, at the output",
              initial_depends=init),
        local("rotor_speed_2", "rad/s", "Rotor 2 speed, as rotor_speed_1", initial_depends=init),
        local("T_m1", "N.m", "Torque modulator state of motor 1 (eq 39)", initial_depends=init),
        local("T_m2", "N.m", "Torque modulator state of motor 2 (eq 39)", initial_depends=init),
        # the chassis states as Plant declares them (ModelStructure/Derivatives)
        local("der_x_t", "m/s", "d x_t / dt", derivative_of="x_t", depends=("x_t_dot",),
              initial_depends=("x_t_dot0", "rig")),
        local("der_theta", "rad/s", "d theta / dt", derivative_of="theta",
              depends=("theta_dot", "theta"), initial_depends=init),
        local("der_x_t_dot", "m/s2", "d x_t_dot / dt", derivative_of="x_t_dot",
              depends=dyn + ("push_force", "torque_cmd"), initial_depends=init),
        local("der_theta_dot", "rad/s2", "d theta_dot / dt", derivative_of="theta_dot",
              depends=dyn + ("push_force", "torque_cmd"), initial_depends=init),
    )
    return ModelSpec(
        model_identifier="PlantHiFi",
        model_name="PlantHiFi",
        description="High-fidelity two-wheeled vehicle for validation: pitch, yaw and planar "
                    "position, two independently driven wheels, wheel-ground friction with "
                    "slip, DC motors with current limit, gearbox Coulomb friction and backlash; "
                    "each effect switchable; RK4 inside fmi2DoStep",
        variables=variables,
        internal=(
            InternalField("x", "double", len(STATES), "state, order of spec.STATES"),
            InternalField("u_cmd", "double", 1, "torque command held over the step"),
            InternalField("u_push", "double", 1, "push force held over the step"),
            InternalField("fallen", "int", 1, "latched ground contact"),
        ),
    )
