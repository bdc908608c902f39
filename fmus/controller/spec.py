"""Controller FMU: the discrete LQG of the design (sections V-VI, discretised), sampled.

At each sample k (t0 + k period):
    y_k      = [x_enc, theta_acc, theta_dot_gyro]            (counts -> SI)
    xhat_k|k = xhat_k|k-1 + M (y_k - C xhat_k|k-1)            (measurement update)
    u_k      = -K (xhat_k|k - [x_ref, 0, 0, 0])
    xhat_k+1|k = Ad xhat_k|k + Bd u_k                         (prediction)
with x_enc = r_w counts encoder_resolution / gear_ratio, theta_acc = atan2(-a_x, a_z) and
theta_dot_gyro = gyro_raw / gyro_sensitivity. Every gain and matrix is a parameter whose
start value comes from the design, so a redesign changes parameters, not the binary.
"""

from __future__ import annotations

import numpy as np

from verifier.fmubuild.fmi_units import ratio_unit
from verifier.fmubuild.spec import (InternalField, ModelSpec, Variable, int_input, output, param,
                                    real_input, vehicle_param)

STATE_NAMES = ("x_t", "theta", "x_t_dot", "theta_dot")
STATE_UNITS = ("m", "rad", "m/s", "rad/s")
MEAS_NAMES = ("y_x", "y_theta", "y_theta_dot")
MEAS_UNITS = ("m", "rad", "rad/s")


def entry_parameters(name: str, values, unit, describe) -> list[Variable]:
    """One parameter per entry of the vector or matrix ``values``, in row-major order: named
    name_i or name_i_j (1-based), C field name[i] or name[i][j] (0-based); ``unit(*index)``
    and ``describe(*index)`` give each entry's unit and description (0-based index)."""
    values = np.asarray(values, dtype=float)
    return [param(f"{name}_" + "_".join(str(k + 1) for k in index), values[index], unit(*index),
                  describe(*index), c_field=name + "".join(f"[{k}]" for k in index))
            for index in np.ndindex(values.shape)]


def matrix_parameters(design) -> list[Variable]:
    """K_j, M_i_j, Ad_i_j, Bd_i, C_i_j (1-based names) with units and design start values."""
    return [
        *entry_parameters("K", np.reshape(design.K, 4),
                          lambda j: ratio_unit("N.m", STATE_UNITS[j]),
                          lambda j: f"State-feedback gain on {STATE_NAMES[j]} "
                                    "(u = -K (xhat - x_ref))"),
        *entry_parameters("M", np.reshape(design.M, (4, 3)),
                          lambda i, j: ratio_unit(STATE_UNITS[i], MEAS_UNITS[j]),
                          lambda i, j: f"Kalman measurement-update gain, {STATE_NAMES[i]} from "
                                       f"{MEAS_NAMES[j]}"),
        *entry_parameters("Ad", np.reshape(design.Ad, (4, 4)),
                          lambda i, j: ratio_unit(STATE_UNITS[i], STATE_UNITS[j]),
                          lambda i, j: "Discrete state matrix (ZOH at period), row "
                                       f"{STATE_NAMES[i]}"),
        *entry_parameters("Bd", np.reshape(design.Bd, 4),
                          lambda i: ratio_unit(STATE_UNITS[i], "N.m"),
                          lambda i: f"Discrete input matrix (ZOH at period), row "
                                    f"{STATE_NAMES[i]}"),
        *entry_parameters("C", np.reshape(design.C, (3, 4)),
                          lambda i, j: ratio_unit(MEAS_UNITS[i], STATE_UNITS[j]),
                          lambda i, j: f"Measurement matrix, {MEAS_NAMES[i]} from "
                                       f"{STATE_NAMES[j]}"),
    ]


def spec(vehicle, design) -> ModelSpec:
    if design is None:
        raise ValueError("the Controller FMU needs a design (verifier.design.design_controller)")
    v = vehicle
    gains = matrix_parameters(design)
    gain_names = tuple(p.name for p in gains)
    conversions = ("encoder_resolution", "gear_ratio", "r_w", "gyro_sensitivity",
                   "accel_sensitivity")
    inputs_int = ("encoder_counts", "gyro_raw", "accel_x_raw", "accel_z_raw")
    state_inputs = tuple(STATE_NAMES)
    everything = (inputs_int + ("x_ref",) + state_inputs + conversions + gain_names
                  + ("full_state", "xhat0_x_t", "xhat0_theta", "xhat0_x_t_dot",
                     "xhat0_theta_dot"))
    meas_deps = (("encoder_counts", "encoder_resolution", "gear_ratio", "r_w"),
                 ("accel_x_raw", "accel_z_raw", "accel_sensitivity"),
                 ("gyro_raw", "gyro_sensitivity"))
    variables = (
        int_input("encoder_counts", 0, "Encoder count of the motor shaft (Sensors)"),
        int_input("gyro_raw", 0, "Gyro int16 reading (Sensors)"),
        int_input("accel_x_raw", 0, "Accelerometer x int16 reading (Sensors)"),
        int_input("accel_z_raw", int(round(v.g * v.accel_sensitivity)),
                  "Accelerometer z int16 reading (Sensors); start: 1 g upright"),
        real_input("x_ref", 0.0, "m", "Position setpoint x_t*"),
        real_input("x_t", 0.0, "m", "True position, used only when full_state"),
        real_input("theta", 0.0, "rad", "True tilt, used only when full_state"),
        real_input("x_t_dot", 0.0, "m/s", "True speed, used only when full_state"),
        real_input("theta_dot", 0.0, "rad/s", "True tilt rate, used only when full_state"),
        param("period", design.period, "s", "Controller sample period; samples at t0 + k period",
              gt=0.0),
        param("full_state", False, None,
              "true: full state feedback from the Real state inputs (section V, no estimator); "
              "false: LQG from the sensor readings"),
        vehicle_param(v, "encoder_resolution", "Motor-shaft angle per encoder count (eq 30)"),
        param("gear_ratio", v.gear_ratio, "1", "Motor revolutions per wheel revolution",
              gt=0.0),
        vehicle_param(v, "r_w", "Wheel radius"),
        vehicle_param(v, "gyro_sensitivity", "Gyro LSB per rad/s"),
        vehicle_param(v, "accel_sensitivity", "Accelerometer LSB per m/s^2"),
        *gains,
        param("xhat0_x_t", 0.0, "m", "Initial prediction xhat_0|-1 of x_t", c_field="xhat0[0]"),
        param("xhat0_theta", 0.0, "rad", "Initial prediction of theta", c_field="xhat0[1]"),
        param("xhat0_x_t_dot", 0.0, "m/s", "Initial prediction of x_t_dot", c_field="xhat0[2]"),
        param("xhat0_theta_dot", 0.0, "rad/s", "Initial prediction of theta_dot",
              c_field="xhat0[3]"),
        output("torque_cmd", "N.m", "Wheel torque command u_k = -K (xhat_k|k - x_ref), held",
               variability="discrete", initial_depends=everything),
        output("xhat_x_t", "m", "Estimate xhat_k|k of x_t", variability="discrete",
               initial_depends=everything, c_field="xhat[0]"),
        output("xhat_theta", "rad", "Estimate of theta", variability="discrete",
               initial_depends=everything, c_field="xhat[1]"),
        output("xhat_x_t_dot", "m/s", "Estimate of x_t_dot", variability="discrete",
               initial_depends=everything, c_field="xhat[2]"),
        output("xhat_theta_dot", "rad/s", "Estimate of theta_dot", variability="discrete",
               initial_depends=everything, c_field="xhat[3]"),
        output("y_x", "m", "Measured x_enc = r_w counts encoder_resolution / gear_ratio "
               "(= x_t - r_w theta)", variability="discrete", initial_depends=meas_deps[0],
               c_field="y[0]"),
        output("y_theta", "rad", "Measured tilt atan2(-a_x, a_z) from the accelerometer",
               variability="discrete", initial_depends=meas_deps[1], c_field="y[1]"),
        output("y_theta_dot", "rad/s", "Measured tilt rate from the gyro",
               variability="discrete", initial_depends=meas_deps[2], c_field="y[2]"),
    )
    return ModelSpec(
        model_identifier="Controller",
        model_name="Controller",
        description="Discrete LQG: counts to SI, Kalman update/predict, u = -K (xhat - x_ref); "
                    "gains and matrices are parameters from the design",
        variables=variables,
        internal=(
            InternalField("xpred", "double", 4, "prediction xhat_k|k-1"),
            InternalField("next_k", "int64_t", 1, "index of the next sample instant"),
            InternalField("u", "double", 1, "held torque command"),
            InternalField("xhat", "double", 4, "held estimate xhat_k|k"),
            InternalField("y", "double", 3, "held converted measurements"),
        ),
    )
