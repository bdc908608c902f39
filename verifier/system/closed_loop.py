"""The balancing robot's closed loop as a system structure, and its SSP export.

::

    scenario.x_ref ------------------------------------------> controller.x_ref
    scenario.push_force --> plant.push_force
    plant.{motor_angle, motor_speed, imu_omega, imu_ax, imu_az} --> sensors (same names)
    sensors.{encoder_counts, gyro_raw, accel_x_raw, accel_z_raw} --> controller (same names)
    plant.{x_t, theta, x_t_dot, theta_dot} --> controller (same names; used when full_state)
    controller.torque_cmd --> plant.torque_cmd
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

from fmpy import read_model_description

from ..master.variables import variable_records

from ..errors import InputError, ToolError
from ..names import did_you_mean
from .model import Component, Connection, Connector, Parameter, SystemStructure, Unit
from .ssp_write import write_ssp

SYSTEM_NAME = "BalancingRobot"
#: system name -> (SSP system name, FMU model of the ``plant`` component). ``hifi`` runs the
#: same loop on the high-fidelity validation plant PlantHiFi (docs/hifi_plant.md).
SYSTEMS = {"default": (SYSTEM_NAME, "Plant"), "hifi": ("BalancingRobotHiFi", "PlantHiFi")}
#: instance name -> FMU model name (file stem)
COMPONENTS = {"scenario": "Scenario", "plant": "Plant", "sensors": "Sensors",
              "controller": "Controller"}
_PLANT_MODELS = {model.lower(): model for _, model in SYSTEMS.values()}

_PLANT_TO_SENSORS = ("motor_angle", "motor_speed", "imu_omega", "imu_ax", "imu_az")
_SENSORS_TO_CONTROLLER = ("encoder_counts", "gyro_raw", "accel_x_raw", "accel_z_raw")
_STATE = ("x_t", "theta", "x_t_dot", "theta_dot")

#: (start element, start connector, end element, end connector)
CONNECTIONS: tuple[tuple[str, str, str, str], ...] = (
    ("scenario", "push_force", "plant", "push_force"),
    ("controller", "torque_cmd", "plant", "torque_cmd"),
    *(("plant", v, "sensors", v) for v in _PLANT_TO_SENSORS),
    *(("sensors", v, "controller", v) for v in _SENSORS_TO_CONTROLLER),
    ("scenario", "x_ref", "controller", "x_ref"),
    *(("plant", v, "controller", v) for v in _STATE),
)


def _instance_name(key: str) -> str:
    stem = Path(key).stem if key.endswith(".fmu") else key
    low = stem.lower()
    if low not in COMPONENTS:
        raise ToolError(f"unknown FMU '{key}' for the closed loop (expected "
                        f"{', '.join(COMPONENTS.values())})")
    return low


def system_plant(system: str) -> str:
    """FMU model of the ``plant`` component of closed loop ``system`` (a key of SYSTEMS)."""
    if system not in SYSTEMS:
        raise InputError(f"unknown system '{system}'{did_you_mean(system, SYSTEMS)} "
                         f"(systems: {', '.join(SYSTEMS)})")
    return SYSTEMS[system][1]


def closed_loop_fmus(fmus: dict, system: str = "default") -> dict[str, Path]:
    """Instance name -> FMU path of the closed loop ``system`` from ``fmus`` as
    ``build_fmus`` returns them (``{"Plant": path, "PlantHiFi": path, ...}``) or by instance
    name; the plant models the system does not use are left out."""
    plant = system_plant(system)
    named: dict[str, Path] = {}
    for key, path in fmus.items():
        stem = Path(key).stem if key.endswith(".fmu") else key
        model = _PLANT_MODELS.get(stem.lower())
        if model is not None:
            if model == plant:
                named["plant"] = Path(path)
            continue
        named[_instance_name(key)] = Path(path)
    if plant != "Plant" and "plant" not in named:
        raise ToolError(f"the {system} closed loop needs {plant}.fmu")
    return named


def structure_from_fmus(name: str, fmus: dict[str, Path],
                        connections=CONNECTIONS) -> SystemStructure:
    """A :class:`SystemStructure` of the given FMUs (instance name -> .fmu) and connections,
    with every input and output of each FMU as a connector, typed and with units from the
    model descriptions."""
    system = SystemStructure(name=name)
    for inst, path in fmus.items():
        md = read_model_description(str(path), validate=False)
        comp = Component(name=inst, source=f"resources/{Path(path).name}", fmu_path=Path(path))
        for v in variable_records(md).values():   # units through declaredType too
            if v.causality in ("input", "output") and v.type in ("Real", "Integer", "Boolean"):
                comp.connectors[v.name] = Connector(v.name, v.causality, v.type,
                                                    v.unit if v.type == "Real" else None)
        for u in md.unitDefinitions:
            if u.name not in system.units:
                b = u.baseUnit
                exps = {k: getattr(b, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
                        if b is not None and getattr(b, k)}
                system.units[u.name] = Unit(u.name, exps, b.factor if b else 1.0,
                                            b.offset if b else 0.0)
        system.components[inst] = comp
    for se, sc, ee, ec in connections:
        if se not in system.components or ee not in system.components:
            continue
        for elem, conn in ((se, sc), (ee, ec)):
            if conn not in system.components[elem].connectors:
                raise ToolError(f"{COMPONENTS.get(elem, elem)}.fmu has no input/output "
                                f"'{conn}' needed by the closed loop")
        system.connections.append(Connection(se, sc, ee, ec))
    return system


@lru_cache(maxsize=32)
def _variables_cached(path: str, mtime: float) -> dict:
    md = read_model_description(path, validate=False)
    return variable_records(md)


def _variables(path) -> dict:
    """Model variables by name of the FMU at ``path`` (read once per file version)."""
    return _variables_cached(str(path), Path(path).stat().st_mtime)


def add_parameters(system: SystemStructure, parameters: dict[str, Any]) -> None:
    """Bind ``component.variable`` -> value (SI) as SSV parameters, typed from the FMU."""
    for key, value in parameters.items():
        inst, _, var = key.partition(".")
        if inst not in system.components:
            raise InputError(f"unknown component '{inst}'"
                             f"{did_you_mean(inst, system.components)}", field=key)
        comp = system.components[inst]
        variables = _variables(comp.fmu_path)
        if var not in variables:
            raise InputError(f"component {inst} has no variable '{var}'"
                             f"{did_you_mean(var, variables)}", field=key)
        v = variables[var]
        if v.causality not in ("parameter", "input"):
            raise InputError(f"{key} is an {v.causality}, not a parameter", field=key)
        unit = system.units.get(v.unit) if v.unit else None
        if v.type == "Real":
            val = float(value)
            if unit is not None:
                val = (val - unit.offset) / unit.factor
        elif v.type == "Integer":
            val = int(value)
        elif v.type == "Boolean":
            val = bool(value)
        else:
            raise InputError(f"{key}: {v.type} parameters are not supported", field=key)
        comp.parameters[var] = Parameter(var, v.type, val, v.unit if v.type == "Real" else None)
        if v.causality == "parameter" and var not in comp.connectors:
            comp.connectors[var] = Connector(var, "parameter", v.type,
                                             v.unit if v.type == "Real" else None)


def closed_loop_parameters(fmus: dict[str, Path], system: str = "default") -> dict[str, Any]:
    """Every parameter of the closed loop's FMUs with its start value, in SI:
    ``{"plant.m_b": 0.9, ..., "controller.K_1": ..., "sensors.gyro_sensitivity": ...}``.

    ``fmus`` as for :func:`export_ssp` (``{"Plant": path, ...}`` or instance names). The
    start values are what ``verify build`` compiled in from the vehicle (plant physics, sensor
    specs) and the controller design (gains, observer matrices), so
    ``export_ssp(fmus, out, closed_loop_parameters(fmus))`` writes a package whose SSV files
    hold every parameter value of the closed loop.
    """
    out: dict[str, Any] = {}
    named = closed_loop_fmus(fmus, system)
    for inst in COMPONENTS:
        if inst not in named:
            continue
        md = read_model_description(str(named[inst]), validate=False)
        units = {u.name: u.baseUnit for u in md.unitDefinitions}
        for v in md.modelVariables:
            if v.causality != "parameter" or v.start is None or \
                    v.type not in ("Real", "Integer", "Boolean"):
                continue
            if v.type == "Boolean":
                value: Any = str(v.start).strip().lower() in ("true", "1")
            elif v.type == "Integer":
                value = int(v.start)
            else:
                value = float(v.start)
                base = units.get(v.unit) if v.unit else None
                if base is not None:
                    value = base.factor * value + base.offset   # to SI, as add_parameters expects
            out[f"{inst}.{v.name}"] = value
    return out


def export_ssp(fmus: dict[str, Path], out_path: str | Path,
               parameters: dict[str, Any] | None = None, *, start_time: float = 0.0,
               stop_time: float = 10.0, system: str = "default") -> Path:
    """Write the closed loop of ``fmus`` (as returned by ``verifier.build.build_fmus``:
    ``{"Plant": path, ...}``; instance names are the lower-case model names) to ``out_path``.

    ``parameters`` (``component.variable`` -> SI value) go to one SSV parameter set per
    component (``resources/<component>.ssv``, bound by an ``ssd:ParameterBinding`` on the
    component): :func:`closed_loop_parameters` gives every parameter of the closed loop,
    :func:`verifier.scenario.scenario_parameters` of a scenario makes the package reproduce
    that scenario in any SSP engine. ``system``: ``default`` (Plant) or ``hifi`` (PlantHiFi as
    the ``plant`` component, SSP system BalancingRobotHiFi).
    """
    named = closed_loop_fmus(fmus, system)
    ordered = {inst: named[inst] for inst in COMPONENTS if inst in named}
    structure = structure_from_fmus(SYSTEMS[system][0], ordered)
    structure.start_time, structure.stop_time = start_time, stop_time
    if parameters:
        add_parameters(structure, parameters)
    return write_ssp(structure, out_path)
