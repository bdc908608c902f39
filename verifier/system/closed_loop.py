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

import math
from pathlib import Path
from typing import Any

from ..errors import InputError, ToolError
from ..fmubuild.models import MODELS
from ..names import did_you_mean
from .default_system import SSP_NAME, build_into, cached_ssp
from .model import Component, Connection, Connector, Parameter, SystemStructure, Unit
from .variables import (BASE_UNITS, read_model_description, read_variables, unit_definitions,
                        variable_records)

SYSTEM_NAME = "BalancingRobot"
#: system name -> (SSP system name, FMU model of the ``plant`` component). ``hifi`` runs the
#: same loop on the high-fidelity validation plant PlantHiFi (docs/hifi_plant.md).
SYSTEMS = {"default": (SYSTEM_NAME, "Plant"), "hifi": ("BalancingRobotHiFi", "PlantHiFi")}
_DEFAULT_MODELS = {m.instance: m.name for m in MODELS.values() if m.replaces is None}
#: instance name -> FMU model name (file stem) of the default loop, in the SSD's order
COMPONENTS = {inst: _DEFAULT_MODELS[inst] for inst in ("scenario", "plant", "sensors",
                                                       "controller")}
_PLANT_MODELS = {m.name.lower(): m.name for m in MODELS.values() if m.instance == "plant"}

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


def system_of(fmus) -> str:
    """The key of SYSTEMS whose plant model is among ``fmus`` (``{"PlantHiFi": path, ...}``;
    ``default`` when none is)."""
    stems = {(Path(k).stem if k.endswith(".fmu") else k).lower() for k in fmus}
    for key, (_, plant) in SYSTEMS.items():
        if key != "default" and plant.lower() in stems:
            return key
    return "default"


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
        md = read_model_description(path)
        comp = Component(name=inst, source=f"resources/{Path(path).name}", fmu_path=Path(path))
        for v in variable_records(md).values():   # units through declaredType too
            if v.causality in ("input", "output") and v.type in ("Real", "Integer", "Boolean"):
                comp.connectors[v.name] = Connector(v.name, v.causality, v.type,
                                                    v.unit if v.type == "Real" else None)
        for u in unit_definitions(md).values():
            if u.name not in system.units:
                exps = {k: e for k, e in zip(BASE_UNITS, u.exponents or ()) if e}
                system.units[u.name] = Unit(u.name, exps, u.factor, u.offset)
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


def add_parameters(system: SystemStructure, parameters: dict[str, Any]) -> None:
    """Bind ``component.variable`` -> value (SI) as SSV parameters, typed from the FMU."""
    for key, value in parameters.items():
        inst, _, var = key.partition(".")
        if inst not in system.components:
            raise InputError(f"unknown component '{inst}'"
                             f"{did_you_mean(inst, system.components)}", field=key)
        comp = system.components[inst]
        variables = read_variables(comp.fmu_path)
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
        for v in read_variables(named[inst]).values():
            if v.causality != "parameter" or v.start is None or \
                    v.type not in ("Real", "Integer", "Boolean"):
                continue
            if v.type == "Boolean":
                value: Any = str(v.start).strip().lower() in ("true", "1")
            elif v.type == "Integer":
                value = int(v.start)
            else:
                value = float(v.start)
                if v.unit_definition is not None:   # to SI, as add_parameters expects
                    value = v.unit_definition.to_si(value)
            out[f"{inst}.{v.name}"] = value
    return out


def export_ssp(fmus: dict[str, Path], out_path: str | Path,
               parameters: dict[str, Any] | None = None, *, start_time: float = 0.0,
               stop_time: float = 10.0, system: str = "default") -> Path:
    """Write the closed loop of ``fmus`` (as returned by ``verifier.fmubuild.build_fmus``:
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
    from .ssp_write import write_ssp   # not on a run's path: writing SSPs only

    return write_ssp(structure, out_path)


# ------------------------------------------------------------------------------------------
# what the generic master is given for this system

#: the closed loop's stop condition: Boolean output -> (run status and event kind, reason)
STOP_OUTPUTS = {"plant.fallen": ("fallen", "the chassis touched the ground")}


def stop_outputs(insts) -> dict[str, tuple[str, str]]:
    """The declared stop outputs present in a system: ``insts`` maps instance names to
    loaded FMUs (``.variables``); an output counts when its component has it as a Boolean
    output (another system may reuse the name ``plant`` for something else)."""
    out = {}
    for key, value in STOP_OUTPUTS.items():
        comp, _, var = key.partition(".")
        v = insts[comp].variables.get(var) if comp in insts else None
        if v is not None and v.causality == "output" and v.type == "Boolean":
            out[key] = value
    return out


_DEFAULT_BUILD: dict[str, Path] = {}


def default_ssp(build_dir: str | Path | None = None) -> Path:
    """The closed loop's SSP: ``fmus/build/BalancingRobot.ssp`` if ``verify build`` made it
    (current directory first, then the source tree), else the FMUs are built once into the
    cache folder of :mod:`verifier.system.default_system` (the same folder for the same
    sources in every process, built atomically). ``build_dir``: build into that folder
    instead (once per process)."""
    if build_dir is None:
        from ..fmubuild.models import FMUS_DIR   # not the builder: a run builds nothing
        for candidate in (Path("fmus/build") / SSP_NAME, FMUS_DIR / "build" / SSP_NAME):
            if candidate.is_file():
                return candidate.resolve()  # workers may run in another folder
    key = str(build_dir)
    if key not in _DEFAULT_BUILD or not _DEFAULT_BUILD[key].is_file():
        _DEFAULT_BUILD[key] = build_into(Path(build_dir)) if build_dir else cached_ssp()
    return _DEFAULT_BUILD[key]


def component_model(components, inst: str) -> str | None:
    """The project FMU model of instance ``inst`` in ``components`` (None if absent).

    ``components``: instance names (then ``plant`` is Plant), or a mapping of instance
    names to loaded FMUs (``.md``) or FMU paths, whose model name tells the plant of the
    system apart (Plant or PlantHiFi: ``system: hifi`` must get PlantHiFi's parameters, the
    ``hifi:`` section of its vehicle among them)."""
    if inst not in components:
        return None
    model = COMPONENTS[inst]
    if isinstance(components, dict):
        item = components[inst]
        md = getattr(item, "md", None)
        if md is None and isinstance(item, (str, Path)):
            md = read_model_description(item)
        name = getattr(md, "modelName", None)
        if inst == "plant" and name in _PLANT_MODELS.values():
            model = name
    return model


def model_parameters(components, vehicle=None, design=None) -> dict[str, Any]:
    """Parameter values of the project's FMUs for another ``vehicle`` and/or ``design`` (the
    start values their specs would give), so a run can use them without rebuilding.
    ``components``: the instance names present in the system, or instance name -> loaded
    FMU or path (see :func:`component_model`)."""
    from ..fmubuild.builder import model_spec, resolve_design, resolve_vehicle

    v = resolve_vehicle(vehicle)
    d = resolve_design(v, design)
    out: dict[str, Any] = {}
    for inst in COMPONENTS:
        model = component_model(components, inst)
        if model is None or model == "Scenario":
            continue
        for var in model_spec(model, v, d).variables:
            if var.causality == "parameter":
                out[f"{inst}.{var.name}"] = var.start
    return out


_GAINS = ("controller.K_", "controller.M_", "controller.Ad_", "controller.Bd_", "controller.C_")


def design_for_period(insts, settings: dict[str, Any], vehicle, design):
    """The design to use when a run changes ``controller.period``.

    The Controller's gains were designed for the period it was built with; running it at
    another period with those gains is a different, untested controller. So a run that sets
    the period without setting any gain gets the whole LQG re-derived at that period (from
    its vehicle and design inputs), exactly what ``verify build --period`` would compile in.
    ``settings``: ``component.variable`` -> SI value of every parameter the run sets (None
    for a value that cannot be read; it is reported with its field when applied).
    """
    if "controller" not in insts:
        return design
    period = settings.get("controller.period")
    if period is None or any(k.startswith(_GAINS) for k in settings):
        return design
    from ..fmubuild.builder import resolve_vehicle
    from ..design import DesignInputs, design_controller

    if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
        return design  # the FMU refuses it with its own message
    base = getattr(design, "inputs", None) or DesignInputs()
    return design_controller(resolve_vehicle(vehicle), base.with_values(period=float(period)))




def run_model_values(insts, settings: dict[str, Any], vehicle, design) -> dict[str, Any]:
    """``component.variable`` -> value (in the FMU variable's unit) of the closed loop's
    parameters for another ``vehicle`` and/or ``design`` - with the controller re-derived
    when the run changes ``controller.period`` - or {} when neither is given."""
    design = design_for_period(insts, settings, vehicle, design)
    if vehicle is None and design is None:
        return {}
    return model_parameters(insts, vehicle, design)
