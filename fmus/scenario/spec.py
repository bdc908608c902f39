"""Scenario FMU: a source of the position setpoint x_ref(t) and a rectangular push F(t).

``setpoint_kind`` (Integer):
    0 constant  x_ref = value
    1 step      x_ref = initial for t < step_time, final after
    2 sine      x_ref = offset + amplitude sin(2 pi t / period + phase)
    3 ramp      x_ref = initial + slope max(0, t - ramp_start)
    4 table     linear interpolation of (table_t_i, table_x_i), i = 1..table_n (<= 64, times
                non-decreasing), held beyond the ends
Push: push_force = push_amplitude for push_time <= t < push_time + push_duration, else 0, both
ends compared with a tolerance of 1e-9 (1 s + |t|) so that rounding of t + h does not move
them off the communication grid (verifier.scenario.Push.value: the same definition).
Outputs are evaluated at the FMU's current time (t0 after initialisation, t + h after a step).
"""

from __future__ import annotations

from verifier.fmubuild.spec import ModelSpec, output, param

TABLE_SIZE = 64
KINDS = {"constant": 0, "step": 1, "sine": 2, "ramp": 3, "table": 4}


def spec(vehicle=None, design=None) -> ModelSpec:
    setpoint = ("setpoint_kind", "value", "step_time", "initial", "final", "offset", "amplitude",
                "period", "phase", "ramp_start", "slope", "table_n") \
        + tuple(f"table_t_{i}" for i in range(1, TABLE_SIZE + 1)) \
        + tuple(f"table_x_{i}" for i in range(1, TABLE_SIZE + 1))
    table = []
    for i in range(1, TABLE_SIZE + 1):
        table.append(param(f"table_t_{i}", 0.0, "s", f"Time of table point {i}",
                           c_field=f"table_t[{i - 1}]"))
    for i in range(1, TABLE_SIZE + 1):
        table.append(param(f"table_x_{i}", 0.0, "m", f"Setpoint of table point {i}",
                           c_field=f"table_x[{i - 1}]"))
    variables = (
        param("setpoint_kind", 0, None,
              "Setpoint shape: 0 constant (value), 1 step (initial before step_time, final "
              "after), 2 sine (offset + amplitude sin(2 pi t/period + phase)), 3 ramp "
              "(initial + slope max(0, t - ramp_start)), 4 table (linear in table_t_i, "
              "table_x_i for i <= table_n, held beyond the ends)", min=0, max=4),
        param("value", 0.0, "m", "kind 0: constant setpoint"),
        param("step_time", 0.0, "s", "kind 1: time of the step"),
        param("initial", 0.0, "m", "kinds 1 and 3: setpoint before the step / ramp start"),
        param("final", 0.0, "m", "kind 1: setpoint after the step"),
        param("offset", 0.0, "m", "kind 2: mean of the sine"),
        param("amplitude", 0.0, "m", "kind 2: amplitude of the sine"),
        param("period", 1.0, "s", "kind 2: period of the sine", gt=0.0),
        param("phase", 0.0, "rad", "kind 2: phase of the sine at t = 0"),
        param("ramp_start", 0.0, "s", "kind 3: time the ramp starts"),
        param("slope", 0.0, "m/s", "kind 3: slope of the ramp"),
        param("table_n", 0, None, f"kind 4: number of table points (1..{TABLE_SIZE})",
              min=0, max=TABLE_SIZE),
        *table,
        param("push_time", 0.0, "s", "Start of the rectangular push"),
        param("push_amplitude", 0.0, "N",
              "Horizontal force during the push (at the centre of mass); the output "
              "push_force carries the pulse"),
        param("push_duration", 0.0, "s", "Duration of the push (0: no push)", min=0.0),
        output("x_ref", "m", "Position setpoint x_t*(t) at the current time",
               initial_depends=setpoint),
        output("push_force", "N", "Push force F(t) at the current time",
               initial_depends=("push_time", "push_amplitude", "push_duration")),
    )
    return ModelSpec(
        model_identifier="Scenario",
        model_name="Scenario",
        description="Source of the position setpoint x_ref(t) and a rectangular push pulse",
        variables=variables,
    )
