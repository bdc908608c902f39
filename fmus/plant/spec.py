"""Plant FMU: nonlinear vehicle of eq 14 with torque modulator (eq 39), saturation and push.

Start values come from the vehicle file; every physical constant is a parameter, so a changed
vehicle only changes parameters. See model.c for the equations.
"""

from __future__ import annotations

from verifier.fmubuild.spec import (InternalField, ModelSpec, local, output, param, real_input,
                                    vehicle_param)

STATES = ("x_t", "theta", "x_t_dot", "theta_dot", "T_m")

#: parameters the accelerations depend on
PHYSICS = ("m_b", "I_b", "l", "r_w", "m_w", "I_w", "b_w", "g", "n_motors", "torque_max")
INITIAL_STATE = ("x_t0", "theta0", "x_t_dot0", "theta_dot0", "T_m0")


def spec(vehicle, design=None) -> ModelSpec:
    v = vehicle
    dyn_states = ("theta", "x_t_dot", "theta_dot", "T_m")
    dyn_init = ("theta0", "x_t_dot0", "theta_dot0", "T_m0") + PHYSICS + (
        "push_force", "push_model", "ground_contact", "ground_angle")
    variables = (
        # -- inputs -----------------------------------------------------------------------
        real_input("torque_cmd", 0.0, "N.m",
                   "Total wheel torque command T_w* of both motors, input of the modulator (eq 39)"),
        real_input("push_force", 0.0, "N",
                   "Horizontal push F on the chassis (at the centre of mass, see push_model)"),
        # -- parameters: vehicle (Table I, section IV-D) ----------------------------------
        vehicle_param(v, "m_b", "Chassis mass (Table I)"),
        vehicle_param(v, "I_b", "Chassis inertia about the wheel axis (Table I)"),
        vehicle_param(v, "l", "Axle to chassis centre of mass (Table I)"),
        vehicle_param(v, "r_w", "Wheel radius (Table I)"),
        vehicle_param(v, "m_w", "Mass of one wheel (Table I)"),
        vehicle_param(v, "I_w", "Inertia of one wheel about its axis (Table I)"),
        vehicle_param(v, "b_w", "Wheel-ground damping per wheel (Table I, eq 10)"),
        vehicle_param(v, "g", "Gravity"),
        param("n_motors", float(v.n_motors), "1",
              "Number of wheels, each driven by one motor (2 in eq 14)", min=1.0),
        param("gear_ratio", v.gear_ratio, "1", "Motor revolutions per wheel revolution (1:34)"),
        vehicle_param(v, "tau_m",
                      "Torque modulator time constant (eq 39); 0 applies the command at once"),
        vehicle_param(v, "torque_max", "Saturation of the total wheel torque |T_w| (both motors)"),
        vehicle_param(v, "imu_distance", "IMU distance from the axle along the chassis"),
        vehicle_param(v, "ground_angle", "|theta| at which the chassis touches the ground"),
        param("ground_contact", True, None,
              "true: the chassis stops on the ground at |theta| = ground_angle (inelastic) and "
              "'fallen' latches; false: no ground, the pendulum may swing through (Fig 2)"),
        param("push_model", 0, None,
              "How push_force acts: 0 = horizontal force at the centre of mass "
              "(Q_x += F, Q_theta += F l cos(theta)); 1 = torque at the pivot T_d = F l "
              "(eq 13, Q_theta only)", min=0, max=1),
        param("max_step", 1e-4, "s",
              "Largest internal RK4 step; each doStep of h uses ceil(h/max_step) equal steps",
              gt=0.0),
        # -- parameters: initial state (eq 21) --------------------------------------------
        param("x_t0", 0.0, "m", "Initial position x_t(t0)"),
        param("theta0", 0.0, "rad", "Initial tilt theta(t0)"),
        param("x_t_dot0", 0.0, "m/s", "Initial speed"),
        param("theta_dot0", 0.0, "rad/s", "Initial tilt rate"),
        param("T_m0", 0.0, "N.m", "Initial modulator torque"),
        # -- outputs ----------------------------------------------------------------------
        output("x_t", "m", "Position of the axle x_t (eq 19)",
               depends=("x_t",), initial_depends=("x_t0",)),
        output("theta", "rad", "Tilt of the chassis from the vertical (eq 19)",
               depends=("theta",), initial_depends=("theta0", "ground_contact", "ground_angle")),
        output("x_t_dot", "m/s", "Speed of the axle",
               depends=("x_t_dot",), initial_depends=("x_t_dot0",)),
        output("theta_dot", "rad/s", "Tilt rate",
               depends=("theta_dot",),
               initial_depends=("theta0", "theta_dot0", "ground_contact", "ground_angle")),
        output("wheel_angle", "rad", "Wheel angle phi = x_t / r_w (eq 1)",
               depends=("x_t",), initial_depends=("x_t0", "r_w")),
        output("wheel_speed", "rad/s", "Wheel speed x_t_dot / r_w",
               depends=("x_t_dot",), initial_depends=("x_t_dot0", "r_w")),
        output("wheel_speed_rpm", "rpm", "Wheel speed in revolutions per minute",
               depends=("x_t_dot",), initial_depends=("x_t_dot0", "r_w")),
        output("motor_angle", "rad",
               "Motor-shaft angle relative to the chassis, gear_ratio (x_t/r_w - theta)",
               depends=("x_t", "theta"),
               initial_depends=("x_t0", "theta0", "r_w", "gear_ratio", "ground_contact",
                                "ground_angle")),
        output("motor_speed", "rad/s", "Motor-shaft speed, gear_ratio (x_t_dot/r_w - theta_dot)",
               depends=("x_t_dot", "theta_dot"),
               initial_depends=("x_t_dot0", "theta_dot0", "theta0", "r_w", "gear_ratio",
                                "ground_contact", "ground_angle")),
        output("gearbox_speed_rpm", "rpm",
               "Gearbox output speed relative to the chassis (x_t_dot/r_w - theta_dot), where "
               "the motors' 110 rpm limit of section IV-D applies",
               depends=("x_t_dot", "theta_dot"),
               initial_depends=("x_t_dot0", "theta_dot0", "theta0", "r_w", "ground_contact",
                                "ground_angle")),
        output("torque", "N.m", "Wheel torque T_w applied: modulator output after saturation",
               depends=("T_m",), initial_depends=("T_m0", "torque_max")),
        output("imu_omega", "rad/s", "Angular rate at the IMU (chassis pitch rate)",
               depends=("theta_dot",),
               initial_depends=("theta0", "theta_dot0", "ground_contact", "ground_angle")),
        output("imu_ax", "m/s2",
               "Specific force at the IMU along the chassis x axis (cos th, -sin th); "
               "at rest -g sin(theta)",
               depends=dyn_states, initial_depends=dyn_init + ("imu_distance",)),
        output("imu_az", "m/s2",
               "Specific force at the IMU along the chassis axis (sin th, cos th); "
               "at rest g cos(theta)",
               depends=dyn_states, initial_depends=dyn_init + ("imu_distance",)),
        output("fallen", None, "Latched once |theta| >= ground_angle while ground_contact",
               type="Boolean", depends=("theta",),
               initial_depends=("theta0", "ground_angle", "ground_contact")),
        # -- states beyond the outputs and the state derivatives ----------------------------
        local("T_m", "N.m", "Torque modulator state (before saturation), eq 39",
              initial_depends=("T_m0",)),
        local("der_x_t", "m/s", "d x_t / dt", derivative_of="x_t", depends=("x_t_dot",),
              initial_depends=("x_t_dot0",)),
        local("der_theta", "rad/s", "d theta / dt", derivative_of="theta",
              depends=("theta_dot",), initial_depends=("theta_dot0", "theta0", "ground_contact",
                                                      "ground_angle")),
        local("der_x_t_dot", "m/s2", "d x_t_dot / dt (eq 14)", derivative_of="x_t_dot",
              depends=dyn_states + ("push_force",), initial_depends=dyn_init),
        local("der_theta_dot", "rad/s2", "d theta_dot / dt (eq 14)", derivative_of="theta_dot",
              depends=dyn_states + ("push_force",), initial_depends=dyn_init),
        local("der_T_m", "N.m/s", "d T_m / dt = (torque_cmd - T_m) / tau_m (eq 39)",
              derivative_of="T_m", depends=("T_m", "torque_cmd"),
              initial_depends=("T_m0", "torque_cmd", "tau_m")),
    )
    return ModelSpec(
        model_identifier="Plant",
        model_name="Plant",
        description="Self-balancing two-wheeled vehicle: nonlinear eq 14 with both wheels, "
                    "wheel-ground damping, first-order torque modulator, saturation and push; "
                    "fixed-step RK4 inside fmi2DoStep",
        variables=variables,
        internal=(
            InternalField("x", "double", 5, "state [x_t, theta, x_t_dot, theta_dot, T_m]"),
            InternalField("u_cmd", "double", 1, "torque command held over the step"),
            InternalField("u_push", "double", 1, "push force held over the step"),
            InternalField("fallen", "int", 1, "latched ground contact"),
        ),
    )
