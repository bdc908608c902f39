"""``simulate()``: load the system, check it, initialise, run the fixed-step loop, log.

Order of work, so that bad input never leaves a log behind: read the SSP, load every FMU's
model description, check connections (names, causality, types, units) and parameter
overrides (names with did-you-mean, types, units), derive the scheme's order - only then open
the log and instantiate the FMUs.
"""

from __future__ import annotations

import ctypes
import json
import math
import platform as _platform
import shutil
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, ToolError
from ..log.data import Event, Signal
from ..log.writer import (META_PARAMETERS, META_RUN, META_SCENARIO, META_SHA256, META_SIGNALS,
                          META_VERSIONS, LogWriter)
from ..names import did_you_mean
from ..scenario import (MAX_STEPS, Scenario, load_scenario_file, normalise_scheme,
                        scenario_parameters)
from ..system.model import SystemStructure
from ..system.ssp_read import read_ssp
from .fmu import STATUS, FMUInstance, FMUStatusError, settable_before_initialization, sha256
from .graph import check_order, gauss_seidel_order, initialization_order
from .loop import StepFailure, run_steps
from .observers import LogObserver, Recorder
from .plan import TYPES, CompPlan, TypedBuffer

#: largest in-memory record of a run (``record=True``) [bytes]
MAX_RECORD_BYTES = 2 * 2 ** 30

_PINT_DIM = {"kg": "[mass]", "m": "[length]", "s": "[time]", "A": "[current]",
             "K": "[temperature]", "mol": "[substance]", "cd": "[luminosity]"}


@dataclass
class RunResult:
    """Outcome of :func:`simulate`.

    ``signals`` by ``component.variable`` (time grid t0 + k h up to where the run stopped);
    ``status`` is ``completed``, ``fallen``, ``terminated`` (a component ended the simulation:
    fmi2Discard with fmi2Terminated), ``discard``, ``error`` or ``fatal``; ``events``
    lists what happened (fallen, FMU errors and warnings); ``fmu_time`` is the wall time
    spent inside FMU calls when ``profile=True``.
    """

    signals: dict[str, Signal]
    status: str
    events: list[Event]
    scheme: str
    order: list[str]
    step: float
    start: float
    end_time: float
    steps: int
    message: str = ""
    log: Path | None = None
    ssp: Path | None = None
    wall_time: float = 0.0
    fmu_time: float | None = None
    parameters: dict[str, Any] = field(default_factory=dict)
    #: CPU time [s] of the stepping loop, the observers' chunk work included (benchmarks)
    loop_cpu: float = 0.0

    def __getitem__(self, name: str) -> Signal:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no signal {name!r}{did_you_mean(name, self.signals)}") from None

    @property
    def ok(self) -> bool:
        return self.status in ("completed", "fallen", "terminated")


# ------------------------------------------------------------------------------------------
# default system


_DEFAULT_BUILD: dict[str, Path] = {}


def default_ssp(build_dir: str | Path | None = None) -> Path:
    """The closed loop's SSP: ``fmus/build/BalancingRobot.ssp`` if ``verify build`` made it
    (current directory first, then the source tree), else the FMUs are built once into the
    cache folder of :mod:`verifier.master.default_system` (the same folder for the same
    sources in every process, built atomically). ``build_dir``: build into that folder
    instead (once per process)."""
    from .default_system import SSP_NAME, build_into, cached_ssp

    if build_dir is None:
        from ..build.builder import FMUS_DIR
        for candidate in (Path("fmus/build") / SSP_NAME, FMUS_DIR / "build" / SSP_NAME):
            if candidate.is_file():
                return candidate
    key = str(build_dir)
    if key not in _DEFAULT_BUILD or not _DEFAULT_BUILD[key].is_file():
        _DEFAULT_BUILD[key] = build_into(Path(build_dir)) if build_dir else cached_ssp()
    return _DEFAULT_BUILD[key]


def model_parameters(components, vehicle=None, design=None) -> dict[str, Any]:
    """Parameter values of the project's FMUs for another ``vehicle`` and/or ``design`` (the
    start values their specs would give), so a run can use them without rebuilding.
    ``components``: the instance names present in the system."""
    from ..build.builder import model_spec, resolve_design, resolve_vehicle
    from ..system.closed_loop import COMPONENTS

    v = resolve_vehicle(vehicle)
    d = resolve_design(v, design)
    out: dict[str, Any] = {}
    for inst, model in COMPONENTS.items():
        if inst not in components or model == "Scenario":
            continue
        for var in model_spec(model, v, d).variables:
            if var.causality == "parameter":
                out[f"{inst}.{var.name}"] = var.start
    return out


# ------------------------------------------------------------------------------------------
# checks


def _unit_def(inst: FMUInstance, system: SystemStructure, name: str | None):
    """(factor, offset, dimension tuple) of unit ``name`` or None if unknown."""
    if not name:
        return None
    u = inst.units.get(name)
    if u is not None:
        b = u.baseUnit
        if b is None:
            return 1.0, 0.0, (0,) * 7
        return b.factor, b.offset, (b.kg, b.m, b.s, b.A, b.K, b.mol, b.cd)
    su = system.units.get(name)
    if su is not None:
        return su.factor, su.offset, su.dimension()
    return None


def _check_connections(system: SystemStructure, insts: dict[str, FMUInstance]):
    """Validated connections: list of (conn, src var, dst var, factor, offset)."""
    out = []
    for comp in system.components.values():
        inst = insts[comp.name]
        for con in comp.connectors.values():
            v = inst.variables.get(con.name)
            if v is None:
                raise InputError(f"ssd:Connector '{con.name}' of component '{comp.name}': "
                                 f"{inst.path.name} has no such variable"
                                 f"{did_you_mean(con.name, inst.variables)}",
                                 file=_file(con.where), line=_line(con.where))
            if con.type and con.type != v.type:
                raise InputError(f"ssd:Connector '{con.name}' of component '{comp.name}': type "
                                 f"{con.type} but the FMU variable is {v.type}",
                                 file=_file(con.where), line=_line(con.where))
            if con.unit and con.unit != (v.unit or "") and v.type == "Real":
                # the connector describes the FMU's variable: another unit name is only
                # accepted when it is the same unit (same dimension, factor and offset)
                cu = _unit_def(inst, system, con.unit)
                vu = _unit_def(inst, system, v.unit) if v.unit else (1.0, 0.0, (0,) * 7)
                if cu is None or vu is None or cu != vu:
                    raise InputError(f"ssd:Connector '{con.name}' of component '{comp.name}': "
                                     f"unit '{con.unit}' contradicts the FMU, whose variable "
                                     f"is in '{v.unit or '1'}'",
                                     file=_file(con.where), line=_line(con.where))
    fed: dict[str, str] = {}
    for c in system.connections:
        def err(msg, c=c):
            return InputError(f"ssd:Connection {c.start} -> {c.end}: {msg}",
                              file=_file(c.where), line=_line(c.where))
        src_inst, dst_inst = insts[c.start_element], insts[c.end_element]
        sv = src_inst.variables.get(c.start_connector)
        if sv is None:
            raise err(f"component '{c.start_element}' has no variable '{c.start_connector}'"
                      f"{did_you_mean(c.start_connector, src_inst.variables)}")
        dv = dst_inst.variables.get(c.end_connector)
        if dv is None:
            raise err(f"component '{c.end_element}' has no variable '{c.end_connector}'"
                      f"{did_you_mean(c.end_connector, dst_inst.variables)}")
        if sv.causality != "output":
            raise err(f"the start {c.start} is a {sv.causality}, not an output")
        if dv.causality != "input":
            raise err(f"the end {c.end} is a {dv.causality}, not an input")
        if sv.type not in TYPES or dv.type not in TYPES:
            raise err(f"only Real, Integer and Boolean connections are supported "
                      f"({sv.type} -> {dv.type})")
        if sv.type != dv.type:
            raise err(f"type mismatch: {c.start} is {sv.type}, {c.end} is {dv.type}")
        if c.end in fed:
            raise err(f"{c.end} is already fed by {fed[c.end]}")
        fed[c.end] = c.start
        factor, offset = c.factor, c.offset
        if (factor != 1.0 or offset != 0.0) and sv.type != "Real":
            raise err("a linear transformation needs Real connectors")
        if sv.type == "Real" and (sv.unit or dv.unit) and sv.unit != dv.unit:
            su = _unit_def(src_inst, system, sv.unit)
            du = _unit_def(dst_inst, system, dv.unit)
            if su is not None and du is not None:
                if su[2] != du[2]:
                    raise err(f"unit mismatch: {sv.unit} -> {dv.unit} (different dimensions)")
                if not c.suppress_unit_conversion:
                    # y_dst = ((factor x + offset) * f_s + o_s - o_d) / f_d
                    f = su[0] / du[0]
                    factor, offset = factor * f, offset * f + (su[1] - du[1]) / du[0]
            elif sv.unit and dv.unit:
                raise err(f"unit mismatch: {sv.unit} -> {dv.unit} (unit not defined)")
        out.append((c, sv, dv, factor, offset))
    return out


def _file(where: str) -> str | None:
    return where.rsplit(":", 1)[0] if where else None


def _line(where: str) -> int | None:
    try:
        return int(where.rsplit(":", 1)[1]) if where else None
    except (IndexError, ValueError):
        return None


def _dims_of(inst: FMUInstance, system: SystemStructure, unit: str | None):
    u = _unit_def(inst, system, unit)
    if u is None:
        return None
    return {_PINT_DIM[k]: e for k, e in zip(("kg", "m", "s", "A", "K", "mol", "cd"), u[2]) if e}


def _coerce(name: str, v, value, dims, inst, system, error) -> Any:
    """Value of override ``name`` in the FMU variable's own unit and type."""
    if not settable_before_initialization(v):
        raise error(f"{name} is {_a(v.causality)} ({v.variability}, initial "
                    f"{v.initial or 'default'}); only parameters, inputs and start values "
                    "(initial exact or approx) can be set")
    if v.type == "Boolean":
        if not isinstance(value, bool):
            raise error(f"{name} is Boolean; write true or false, got {value!r}")
        return value
    if isinstance(value, bool):
        raise error(f"{name} is {v.type}; got the boolean {value!r}")
    if v.type == "Integer":
        if dims or not float(value).is_integer():
            raise error(f"{name} is an Integer; got {value!r}")
        return int(value)
    if v.type != "Real":
        raise error(f"{name} is a {v.type} variable; only Real, Integer and Boolean can be set")
    unit = v.unit
    want = _dims_of(inst, system, unit) if unit else None
    got = dims or {}
    if want is None and unit not in (None, "1", "") and dims:
        raise error(f"cannot check the unit of {name}: '{unit}' is not defined by the FMU")
    if want is not None and got != want:
        if not got:
            raise error(f"missing unit: {name} is in {unit}; write e.g. '{value} {unit.replace('.', '*')}'")
        raise error(f"wrong dimension for {name} (in {unit}): got {_fmt_dims(got)}, "
                    f"expected {_fmt_dims(want)}")
    ud = _unit_def(inst, system, unit)
    value = float(value)
    if not math.isfinite(value):
        raise error(f"{name} must be a finite number, got {value!r}")
    if ud is not None and dims is not None:
        value = (value - ud[1]) / ud[0]
    return value


def _fmt_dims(d: dict) -> str:
    return " ".join(f"{k}^{v}" if v != 1 else k for k, v in sorted(d.items())) or "1"


# ------------------------------------------------------------------------------------------
# the run


def simulate(scenario: Scenario | str | Path | None = None, *, ssp: str | Path | None = None,
             log: str | Path | None = None, scheme: str | None = None,
             order: list[str] | str | None = None, parameters: dict[str, Any] | None = None,
             step: float | None = None, duration: float | None = None, vehicle=None,
             design=None, record: bool = True, profile: bool = False,
             stop_on_fallen: bool = True, work_dir: str | Path | None = None,
             kernel: str | None = None, observers=None) -> RunResult:
    """Run ``scenario`` on the system of ``ssp`` and return the signals.

    Parameters
    ----------
    scenario : Scenario, path to a YAML file with a ``scenario:`` block, or None
        None: 10 s (or the SSP's DefaultExperiment) with default inputs.
    ssp : path, optional
        SSP 1.0 package; default :func:`default_ssp` (the project's closed loop).
    log : path, optional
        MCAP file to write (streamed during the run).
    scheme : ``"gauss-seidel"`` or ``"jacobi"``, optional
        Overrides the scenario's scheme.
    order : list of component names or ``"a,b,c"``, optional
        Explicit Gauss-Seidel order (default: derived from the connection graph, see
        :mod:`verifier.master.graph`).
    parameters : dict, optional
        ``component.variable`` -> value overrides, applied last: a number, a boolean, or a
        quantity text such as ``"0.02 N*m*s/rad"`` (SI numbers for dimensionless values).
    step, duration : float [s], optional
        Override the scenario's communication step and duration.
    vehicle, design : optional
        Another vehicle (Vehicle or YAML path) and/or controller design: their parameters are
        set on the FMUs for this run, without rebuilding.
    record : bool
        Keep every signal in memory for ``RunResult.signals`` (arrays preallocated for the
        whole run, so memory grows with the run length; a run whose arrays would exceed
        :data:`MAX_RECORD_BYTES` is refused). ``False``: ``RunResult.signals`` is empty and
        memory stays constant whatever the run length - use it with ``log`` when only the
        log is wanted (``verify simulate`` does).
    profile : bool
        Measure the wall time spent inside FMU calls (``RunResult.fmu_time``).
    stop_on_fallen : bool
        Stop when a component's Boolean output ``fallen`` becomes true (an event).
    kernel : ``"c"`` or ``"python"``, optional
        The stepping loop: the compiled kernel (default, :mod:`verifier.master.kernel`) or
        the Python reference loop (:mod:`verifier.master.loop`); both make the same FMU calls
        in the same order and give byte-identical logs. Default: the environment variable
        ``VERIFIER_KERNEL``, else ``"c"``.
    observers : list of :class:`verifier.master.observers.Observer`, optional
        Further observers of the run (after the log writer and the recorder).
    """
    t_wall = time.perf_counter()
    scenario_given = scenario is not None
    scenario = _resolve_scenario(scenario)
    ssp_path = Path(ssp) if ssp is not None else default_ssp()
    tmp = Path(tempfile.mkdtemp(prefix="verifier-run-", dir=work_dir))
    insts: dict[str, FMUInstance] = {}
    try:
        system = read_ssp(ssp_path, tmp / "ssp")
        if not system.components:
            raise InputError("the system has no components", file=str(ssp_path))
        if duration is None and not scenario_given and system.stop_time is not None:
            duration = system.stop_time - (system.start_time or 0.0)
        h = float(step) if step is not None else scenario.step
        dur = float(duration) if duration is not None else scenario.duration
        if not h > 0:
            raise InputError(f"the communication step must be positive, got {h:g} s",
                             field="step")
        if not dur > 0:
            raise InputError(f"the stop time must be after the start time (duration "
                             f"{dur:g} s)", field="duration")
        if not (math.isfinite(h) and math.isfinite(dur)):
            raise InputError(f"step and duration must be finite (step {h:g} s, duration "
                             f"{dur:g} s)", field="duration")
        if dur / h > MAX_STEPS:
            raise InputError(f"duration {dur:g} s with step {h:g} s is {dur / h:.3g} steps, "
                             f"more than the {MAX_STEPS:.0e} a run may have", field="duration")
        n = round(dur / h)
        if abs(n * h - dur) > 1e-9 * max(1.0, dur):
            raise InputError(f"duration {dur:g} s is not a whole number of steps of {h:g} s",
                             field="duration")
        chosen = normalise_scheme(scheme if scheme is not None else scenario.scheme)

        for name, comp in system.components.items():
            insts[name] = FMUInstance(name, comp.fmu_path, where=comp.where,
                                      unzip_dir=tmp / "fmu")
        _check_capabilities(insts)
        connections = _check_connections(system, insts)
        values = _collect_parameters(system, insts, scenario, parameters, vehicle, design,
                                     implicit=scenario_given)

        names = list(system.components)
        edges = [(c.start_element, c.end_element) for c, *_ in connections]
        if order is not None:
            if chosen != "gauss-seidel":
                raise InputError("an explicit order applies to the Gauss-Seidel scheme only",
                                 field="order")
            comp_order = check_order(order.split(",") if isinstance(order, str) else order,
                                     names)
            cut: set | None = None
        elif chosen == "gauss-seidel":
            comp_order, cut = gauss_seidel_order(names, edges,
                                                 [c for c in names if insts[c].stateful])
        else:
            comp_order, cut = names, None
        plans = _plan(comp_order, insts, connections, chosen, cut)
        init_nodes, init_deps = _init_graph(plans, insts, connections)
        init_order = initialization_order(init_nodes, init_deps)
        stop_flag = _stop_flag(plans) if stop_on_fallen else None
        if record:
            need = (n + 1) * sum(p.row_bytes() for p in plans)
            if need > MAX_RECORD_BYTES:
                raise InputError(
                    f"keeping all {n + 1} communication points in memory would need "
                    f"{need / 2 ** 30:.1f} GiB; run with record=False and a log (the log "
                    "streams to disk), or a shorter run or longer step", field="duration")
        for inst in insts.values():
            inst.load()
        kernel = _kernel_choice(kernel)
        if kernel == "c":
            from .kernel import load
            load()   # built (once per machine) before the log is opened
        recorder = Recorder() if record else None
        attached = ([recorder] if recorder else []) + list(observers or ())
        if log is not None:
            attached.insert(0, LogObserver(LogWriter(log)))
        run = _Run(scenario, system, ssp_path, insts, plans, comp_order, cut, chosen, h,
                   scenario.start, n, values, init_order, connections, attached, stop_flag,
                   profile, kernel=kernel, log_path=Path(log) if log is not None else None,
                   recorder=recorder)
        run.explicit = [*scenario.parameters, *(k for k in (parameters or {})
                                                if k not in scenario.parameters)]
        result = run.execute()
        result.wall_time = time.perf_counter() - t_wall
        return result
    finally:
        for inst in insts.values():
            inst.free()
        shutil.rmtree(tmp, ignore_errors=True)


#: communication points per chunk handed to the observers
CHUNK_STEPS = 1024
KERNELS = ("c", "python")
KERNEL_ENV = "VERIFIER_KERNEL"


def _kernel_choice(kernel: str | None) -> str:
    import os

    field = "kernel"
    if kernel is None:
        kernel = os.environ.get(KERNEL_ENV, "").strip() or "c"
        field = KERNEL_ENV
    if kernel not in KERNELS:
        raise InputError(f"unknown kernel {kernel!r}; expected {' or '.join(KERNELS)}"
                         f"{did_you_mean(kernel, KERNELS)}", field=field)
    return kernel


def _resolve_scenario(scenario) -> Scenario:
    if scenario is None:
        return Scenario()
    if isinstance(scenario, Scenario):
        return scenario
    return load_scenario_file(scenario)


def _check_capabilities(insts: dict[str, FMUInstance]) -> None:
    by_model: dict[str, list[str]] = {}
    for name, inst in insts.items():
        by_model.setdefault(inst.cs.modelIdentifier, []).append(name)
    for model, users in by_model.items():
        if len(users) > 1 and insts[users[0]].cs.canBeInstantiatedOnlyOncePerProcess:
            raise InputError(f"components {', '.join(users)} use {model}, which declares "
                             "canBeInstantiatedOnlyOncePerProcess", file=_file(insts[users[1]]
                                                                              .where),
                             line=_line(insts[users[1]].where))


def _collect_parameters(system, insts, scenario: Scenario, overrides, vehicle, design,
                        implicit: bool = True):
    """component -> {variable: value in FMU units}, in precedence: SSV of the SSP <
    vehicle/design < scenario fields (setpoint, push, initial state, seed; only when a scenario
    was given, else the SSP's values stand) < scenario.parameters < overrides."""
    from ..scenario import override_value

    values: dict[str, dict[str, Any]] = {name: {} for name in insts}
    design = _design_for_period(insts, scenario, overrides, vehicle, design)

    def apply(key, value, dims, error, strict=True):
        comp, _, var = key.partition(".")
        if comp not in insts:
            if not strict:
                return
            raise error(f"unknown component '{comp}'{did_you_mean(comp, insts)} "
                        f"(components: {', '.join(insts)})")
        inst = insts[comp]
        v = inst.variables.get(var)
        if v is None:
            raise error(f"component {comp} has no variable '{var}'"
                        f"{did_you_mean(var, inst.variables)}")
        values[comp][var] = _coerce(key, v, value, dims, inst, system, error)

    for comp in system.components.values():
        for p in comp.parameters.values():
            def err(msg, p=p):
                return InputError(f"ssv:Parameter '{p.name}': {msg}", file=_file(p.where),
                                  line=_line(p.where))
            v = insts[comp.name].variables.get(p.name)
            if v is None:
                system.warnings.append(f"{p.where}: parameter '{p.name}' is not a variable of "
                                       f"{comp.name}; ignored (SSP 1.0)")
                continue
            value, dims = p.value, None
            if p.type == "Real" and p.unit and v.unit and p.unit != v.unit:
                src = _unit_def(insts[comp.name], system, p.unit)
                if src is None:
                    raise err(f"unit '{p.unit}' is not defined")
                value = src[0] * value + src[1]   # to SI
                dims = _dims_of(insts[comp.name], system, p.unit) or {}
            elif p.type == "Real" and v.unit:
                # already in the variable's unit
                value = _to_si(insts[comp.name], system, v.unit, value)
                dims = _dims_of(insts[comp.name], system, v.unit)
            apply(f"{comp.name}.{p.name}", value, dims, err)

    if vehicle is not None or design is not None:
        for key, value in model_parameters(insts, vehicle, design).items():
            comp, _, var = key.partition(".")
            v = insts[comp].variables.get(var)
            if v is None:
                continue
            dims = _dims_of(insts[comp], system, v.unit) if v.type == "Real" else None
            value = _to_si(insts[comp], system, v.unit, value) if v.type == "Real" else value
            apply(key, value, dims, lambda m: InputError(m, field="vehicle/design"))

    derived = scenario_parameters(Scenario(setpoint=scenario.setpoint, push=scenario.push,
                                           initial_state=scenario.initial_state,
                                           seed=scenario.seed)) if implicit else {}
    if implicit:
        from .scenario_fields import check_consumed
        check_consumed(scenario, derived, insts)
    for key, value in derived.items():
        comp, _, var = key.partition(".")
        if comp not in insts:
            continue  # a foreign system: fields left at their defaults have no target
        v = insts[comp].variables.get(var)
        if v is None:
            raise ToolError(f"{insts[comp].path.name} has no parameter '{var}' needed for the "
                            "scenario (FMUs and tool out of step: rebuild with verify build)")
        dims = _dims_of(insts[comp], system, v.unit) if v.type == "Real" else None
        apply(key, value, dims, lambda m: ToolError(m))

    for key, value in scenario.parameters.items():
        apply(key, value, scenario.parameter_dims.get(key),
              lambda m, key=key: scenario.parameter_error(key, m))
    for key, raw in (overrides or {}).items():
        def err(msg, key=key):
            return InputError(msg, field=key)
        if "." not in key:
            raise err(f"parameter '{key}' must be 'component.variable'")
        try:
            value, dims = override_value(raw)
        except ValueError as exc:
            raise err(str(exc)) from None
        apply(key, value, dims, err)
    return values


_GAINS = ("controller.K_", "controller.M_", "controller.Ad_", "controller.Bd_", "controller.C_")


def _design_for_period(insts, scenario: Scenario, overrides, vehicle, design):
    """The design to use when a run changes ``controller.period``.

    The Controller's gains were designed for the period it was built with; running it at
    another period with those gains is a different, untested controller. So a run that sets
    the period without setting any gain gets the whole LQG re-derived at that period (from
    its vehicle and design inputs), exactly what ``verify build --period`` would compile in.
    """
    from ..scenario import override_value

    if "controller" not in insts:
        return design
    keys: dict[str, Any] = dict(scenario.parameters)
    for key, raw in (overrides or {}).items():
        if key == "controller.period":
            try:
                keys[key] = override_value(raw)[0]
            except ValueError:
                return design  # reported with its field when the overrides are applied
        else:
            keys[key] = None
    period = keys.get("controller.period")
    if period is None or any(k.startswith(_GAINS) for k in keys):
        return design
    from ..build.builder import resolve_vehicle
    from ..design import DesignInputs, design_controller

    if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
        return design  # the FMU refuses it with its own message
    base = getattr(design, "inputs", None) or DesignInputs()
    return design_controller(resolve_vehicle(vehicle), base.with_values(period=float(period)))


def _to_si(inst, system, unit, value):
    ud = _unit_def(inst, system, unit)
    return ud[0] * value + ud[1] if ud is not None else value


def _plan(order, insts, connections, scheme, cut):
    """CompPlans in ``order`` with buffers and routes."""
    connected_inputs: dict[str, set[str]] = {n: set() for n in insts}
    for c, sv, dv, f, o in connections:
        connected_inputs[c.end_element].add(dv.name)
    plans: dict[str, CompPlan] = {}
    position = {name: i for i, name in enumerate(order)}
    for name in order:
        inst = insts[name]
        bufs = {}
        for t in TYPES:
            outs = [v for v in inst.outputs() if v.type == t]
            ins = [v for v in inst.inputs() if v.type == t and v.name in connected_inputs[name]]
            bufs[t] = TypedBuffer(t, outs, ins)
        plans[name] = CompPlan(name, inst, bufs)
    for c, sv, dv, f, o in connections:
        src, dst = plans[c.start_element], plans[c.end_element]
        sb, db = src.buffers[sv.type], dst.buffers[dv.type]
        # a source later in the order has not stepped when its destination does: its value
        # is the one at t_k, the same at the start of the step (and logged as such)
        later = position[c.start_element] >= position[c.end_element]
        at_start = scheme == "jacobi" or later or (cut is not None and
                                                   (c.start_element, c.end_element) in cut)
        if f == 1.0 and o == 0.0:
            route = (db.inp, db.index_in(dv.name), sb.out, sb.index_out(sv.name))
            (dst.start_routes if at_start else dst.before_routes).append(route)
        else:
            route = (db.inp, db.index_in(dv.name), sb.out, sb.index_out(sv.name), f, o)
            (dst.start_routes_tf if at_start else dst.before_routes_tf).append(route)
    return [plans[n] for n in order]


def _init_graph(plans, insts, connections):
    """Variables and dependencies resolved in initialization mode."""
    nodes: list[str] = []
    deps: dict[str, set[str]] = {}
    connected = {}
    for c, sv, dv, f, o in connections:
        connected[c.end] = c.start
    for p in plans:
        inst = insts[p.name]
        init_deps = inst.initial_dependencies()
        my_inputs = [v.name for t in TYPES for v in p.buffers[t].inputs]
        for t in TYPES:
            for v in p.buffers[t].outputs:
                key = f"{p.name}.{v.name}"
                nodes.append(key)
                d = init_deps.get(v.name, [])
                d = my_inputs if d is None else [x for x in d if x in my_inputs]
                deps[key] = {f"{p.name}.{x}" for x in d}
        for name in my_inputs:
            key = f"{p.name}.{name}"
            nodes.append(key)
            deps[key] = {connected[key]}
    return nodes, deps


def _stop_flag(plans):
    for p in plans:
        b = p.boolean
        for i, v in enumerate(b.outputs):
            if v.name == "fallen":
                return b.out, i, p.name, v.name
    return None


class _Run:
    def __init__(self, scenario, system, ssp_path, insts, plans, order, cut, scheme, h, t0, n,
                 values, init_order, connections, observers, stop_flag, profile,
                 kernel="c", log_path=None, recorder=None):
        self.scenario, self.system, self.ssp_path = scenario, system, ssp_path
        self.insts, self.plans, self.order, self.cut = insts, plans, order, cut
        self.scheme, self.h, self.t0, self.n = scheme, h, t0, n
        self.values, self.init_order, self.connections = values, init_order, connections
        self.observers, self.stop_flag, self.profile = list(observers), stop_flag, profile
        self.kernel, self.log_path, self.recorder = kernel, log_path, recorder
        self.chunk_steps = CHUNK_STEPS
        self.events: list[Event] = []
        self.explicit: list[str] = []   #: parameters set by this run's scenario/overrides
        self.warnings_seen = 0
        self.fmu_time = 0.0
        self.by_name = {p.name: p for p in plans}

    # -- events ----------------------------------------------------------------------------
    def event(self, t: float, kind: str, component: str = "", message: str = "") -> None:
        ev = Event(t, kind, component, message)
        self.events.append(ev)
        for obs in self.observers:
            obs.event(self, ev)

    def on_warning(self, component: str, function: str, t: float) -> None:
        self.warnings_seen += 1
        if self.warnings_seen <= 20:
            msg = self.insts[component].last_message().lstrip(": ")
            self.event(t, "warning", component, f"{function} returned fmi2Warning"
                       + (f": {msg}" if msg else ""))

    # -- metadata --------------------------------------------------------------------------
    def write_metadata(self, w) -> None:
        sc = self.scenario
        w.metadata(META_RUN, {
            "status": "started", "scheme": self.scheme, "order": ",".join(self.order),
            "cut": ",".join(f"{a}->{b}" for a, b in sorted(self.cut or ())),
            "step_s": repr(self.h), "start_s": repr(self.t0),
            "stop_s": repr(self.t0 + self.n * self.h), "steps": str(self.n),
            # the file name only: a path would differ between machines and temp folders;
            # the content is identified by its SHA-256 in the sha256 record
            "seed": str(sc.seed), "ssp": self.ssp_path.name,
            "time_grid": "t_k = start + k * step; log_time = round(t_k * 1e9) ns",
        })
        w.metadata(META_SCENARIO, {
            "file": Path(sc.file).name if sc.file else "", "text": sc.text or "",
            "parsed": json.dumps(_scenario_dict(sc), sort_keys=True),
        })
        hashes = {name: inst.sha256 for name, inst in self.insts.items()}
        hashes["ssp"] = sha256(self.ssp_path)
        w.metadata(META_SHA256, hashes)
        w.metadata(META_VERSIONS, _versions())
        w.metadata(META_PARAMETERS, {f"{c}.{v}": repr(val) for c, vs in self.values.items()
                                     for v, val in sorted(vs.items())})
        w.metadata(META_SIGNALS, {f"{p.name}.{v.name}": (v.unit or "")
                                  for p in self.plans for v, _ in p.fields()})

    # -- FMI calls outside the loop --------------------------------------------------------
    def _call(self, inst: FMUInstance, what: str, status: int) -> None:
        inst.call(what, status)
        if status == 1:
            self.on_warning(inst.name, what, self.t0)

    def initialise(self) -> None:
        t0, t_end = self.t0, self.t0 + self.n * self.h
        for p in self.plans:
            inst = p.inst
            inst.instantiate()
            self._call(inst, "fmi2SetupExperiment",
                       inst.slave.fmi2SetupExperiment(inst.component, 0, 0.0, t0, 1, t_end))
            self._set_values(inst, self.values[p.name], "before initialization")
        for p in self.plans:
            self._call(p.inst, "fmi2EnterInitializationMode",
                       p.inst.slave.fmi2EnterInitializationMode(p.inst.component))
        # direct feedthrough is resolved here only, in dependency order
        connected = {c.end: (c, sv, f, o) for c, sv, dv, f, o in self.connections}
        for key in self.init_order:
            comp, _, var = key.partition(".")
            p = self.by_name[comp]
            inst = p.inst
            v = inst.variables[var]
            b = p.buffers[v.type]
            if v.causality == "output":
                i = b.index_out(var)
                one = (b.out._type_ * 1)()
                get = {"Real": inst.f_getReal, "Integer": inst.f_getInteger,
                       "Boolean": inst.f_getBoolean}[v.type]
                self._call(inst, f"fmi2Get{v.type}({var})",
                           get(inst.component, (ctypes.c_uint * 1)(v.valueReference), 1, one))
                b.out[i] = one[0]
            else:
                c, sv, f, o = connected[key]
                src = self.by_name[c.start_element].buffers[sv.type]
                value = src.out[src.index_out(sv.name)]
                if f != 1.0 or o != 0.0:
                    value = value * f + o
                i = b.index_in(var)
                b.inp[i] = value
                setf = {"Real": inst.f_setReal, "Integer": inst.f_setInteger,
                        "Boolean": inst.f_setBoolean}[v.type]
                one = (b.inp._type_ * 1)(value)
                self._call(inst, f"fmi2Set{v.type}({var})",
                           setf(inst.component, (ctypes.c_uint * 1)(v.valueReference), 1, one))
        for p in self.plans:
            self._call(p.inst, "fmi2ExitInitializationMode",
                       p.inst.slave.fmi2ExitInitializationMode(p.inst.component))
        for p in self.plans:
            inst = p.inst
            for t, get in (("Real", inst.f_getReal), ("Integer", inst.f_getInteger),
                           ("Boolean", inst.f_getBoolean)):
                b = p.buffers[t]
                if b.n_out:
                    self._call(inst, f"fmi2Get{t}",
                               get(inst.component, b.vr_out, b.n_out, b.out))
        # point 0 of a "before" route input is its source's output at t_0, as read after
        # initialization (an FMU may refine its outputs in fmi2ExitInitializationMode); only
        # the buffer changes: the FMU gets the input's next value before it steps
        for p in self.plans:
            p.route_before()

    def _set_values(self, inst: FMUInstance, values: dict[str, Any], when: str) -> None:
        by_type: dict[str, list] = {"Real": [], "Integer": [], "Boolean": []}
        for var, value in values.items():
            v = inst.variables[var]
            by_type[v.type].append((v.valueReference, value))
        for t, setf, ct in (("Real", inst.f_setReal, ctypes.c_double),
                            ("Integer", inst.f_setInteger, ctypes.c_int),
                            ("Boolean", inst.f_setBoolean, ctypes.c_int)):
            items = by_type[t]
            if not items:
                continue
            vrs = (ctypes.c_uint * len(items))(*[vr for vr, _ in items])
            vals = (ct * len(items))(*[int(bool(x)) if t == "Boolean" else x for _, x in items])
            self._call(inst, f"fmi2Set{t} ({when})",
                       setf(inst.component, vrs, len(items), vals))

    def _install_profiler(self) -> None:
        clock = time.perf_counter
        run = self

        def timed(f):
            def call(*args):
                t = clock()
                st = f(*args)
                run.fmu_time += clock() - t
                return st
            return call

        for inst in self.insts.values():
            for name in ("f_doStep", "f_getReal", "f_setReal", "f_getInteger", "f_setInteger",
                         "f_getBoolean", "f_setBoolean"):
                setattr(inst, name, timed(getattr(inst, name)))

    # -- the run ---------------------------------------------------------------------------
    def stepper(self):
        """``run(k_first, k_end)`` of the selected kernel (see :func:`simulate`)."""
        flag = self.stop_flag[:2] if self.stop_flag is not None else None
        if self.kernel == "python":
            if self.profile:
                self._install_profiler()

            def run(k_first, k_end):
                return run_steps(self.plans, k_first, k_end, self.t0, self.h, self.on_warning,
                                 flag)
            return run
        from .kernel import CKernel
        ck = CKernel(self.plans, self.t0, self.h, self.on_warning, flag, self.profile)
        self._ckernel = ck
        return ck.run

    def deliver(self, k0: int, rows: int) -> None:
        for obs in self.observers:
            obs.chunk(self, k0, rows)

    def execute(self) -> RunResult:
        status, message, k_reached = "completed", "", 0
        failed: dict[str, int] = {}
        end: dict[str, Any] = {}
        rejected = False
        chunk = min(self.chunk_steps, self.n)
        for p in self.plans:
            p.allocate_chunk(chunk + 1)
        try:
            for obs in self.observers:
                obs.started(self)
            try:
                self.initialise()
            except FMUStatusError as exc:
                # before the first step an FMU has only seen parameter values (and initial
                # inputs): a refusal is bad input, reported with the FMU's own reason, and
                # no log is left behind
                failed[exc.component] = exc.status
                rejected = True
                raise self.rejected_input(exc) from None
            k0 = k_reached = 0
            self._cpu0 = time.process_time()
            if self.stop_flag is not None and self.stop_flag[0][self.stop_flag[1]]:
                status = "fallen"
            else:
                run = self.stepper()
                while True:
                    k_end = min(k0 + chunk, self.n)
                    try:
                        k_reached = run(k0, k_end)
                    except StepFailure as exc:
                        try:
                            ended = self.terminated(exc, k0)
                        except StepFailure as later:   # failed finishing the step
                            ended, exc = None, later
                        if ended is not None:
                            return self._finish("terminated", ended[1], ended[0], failed, end)
                        failed[exc.component] = exc.status
                        t = self.t0 + exc.k * self.h
                        msg = self.insts[exc.component].last_message().lstrip(": ")
                        status = STATUS[exc.status].lower()
                        message = (f"{exc.component}: {exc.function} at t = {t:.9g} s "
                                   f"returned fmi2{STATUS[exc.status]}"
                                   + (f": {msg}" if msg else ""))
                        # every component not yet logged at point k is logged as it stands
                        # (the start routes of step k are applied already)
                        for p in self.plans[exc.position + (1 if exc.emitted else 0):]:
                            p.capture(exc.k - k0)
                        self.deliver(k0, exc.k - k0 + 1)
                        self.event(t, status, exc.component, message)
                        return self._finish(status, message, exc.k, failed, end)
                    if k_reached < k_end:
                        status = "fallen"
                    if k_reached < k_end or k_reached == self.n:
                        break
                    self.deliver(k0, k_end - k0)
                    k0 = k_end
            # the last communication point: its start routes, then every component as it is
            t = self.t0 + k_reached * self.h
            for p in self.plans:
                p.route_start()
            for p in self.plans:
                p.capture(k_reached - k0)
            self.deliver(k0, k_reached - k0 + 1)
            if status == "fallen":
                message = (f"{self.stop_flag[2]}.{self.stop_flag[3]} became true at "
                           f"t = {t:.9g} s: the chassis touched the ground")
                self.event(t, "fallen", self.stop_flag[2], message)
            return self._finish(status, message, k_reached, failed, end)
        except BaseException as exc:
            end.update({"status": "error", "message": f"master stopped: {exc!r}"})
            raise
        finally:
            self._teardown(failed)
            for obs in self.observers:
                obs.ended(self, end or {"status": "error", "message": "unknown"},
                          discard=rejected)

    def terminated(self, exc: StepFailure, k0: int) -> tuple[int, str] | None:
        """(communication point, message) when ``exc`` is an FMU ending the simulation
        (fmi2Discard from fmi2DoStep and fmi2Terminated true): the run ends cleanly there,
        every component logged up to that point (the chunk from point ``k0`` is handed to
        the observers). None for a real failure."""
        from .loop import complete_step

        inst = self.insts[exc.component]
        if exc.status != 2 or exc.function != "fmi2DoStep":
            return None
        reached = inst.terminated_at()
        if reached is False:
            return None
        k, t_k = exc.k, self.t0 + exc.k * self.h
        # the step is complete when the FMU says it reached t_k+1 (or does not say)
        full = reached is None or reached >= t_k + self.h * (1 - 1e-6)
        if full:
            complete_step(self.plans, k, exc.position, self.t0, self.h, self.on_warning, k0)
            k += 1
            for p in self.plans:
                p.route_start()
            for p in self.plans:
                p.capture(k - k0)
        else:
            for p in self.plans[exc.position + 1:]:
                p.capture(k - k0)
        self.deliver(k0, k - k0 + 1)
        t = self.t0 + k * self.h
        msg = inst.last_message().lstrip(": ")
        message = f"terminated by {exc.component} at t = {t:.9g} s" + (f": {msg}" if msg else "")
        self.event(t, "terminated", exc.component, message)
        return k, message

    def rejected_input(self, exc: FMUStatusError) -> InputError:
        """InputError for an FMU that refused its values in initialization, naming the
        values this run set on it and, for one scenario parameter, its file:line."""
        comp = exc.component
        reason = exc.message or f"{exc.function} returned fmi2{STATUS[exc.status]}"
        mine = [k for k in self.explicit if k.partition(".")[0] == comp]
        text = (f"{comp} rejected its parameter values at initialization "
                f"({exc.function} returned fmi2{STATUS[exc.status]}): {reason}")
        if mine:
            text += f" (set for this run: {', '.join(mine)})"
        in_file = [k for k in mine if k in self.scenario.parameters]
        if len(in_file) == 1 and self.scenario.file:
            return self.scenario.parameter_error(in_file[0], text)
        return InputError(text, field=mine[0] if len(mine) == 1 else None)

    def _finish(self, status, message, k_last, failed, end) -> RunResult:
        loop_cpu = time.process_time() - getattr(self, "_cpu0", time.process_time())
        if getattr(self, "_ckernel", None) is not None and self.profile:
            self.fmu_time = self._ckernel.fmu_time.value
        t_end = self.t0 + max(k_last, 0) * self.h
        end.update({"status": status, "message": message, "end_time_s": repr(t_end),
                    "steps_done": str(max(k_last, 0)),
                    "failed_components": ",".join(sorted(failed))})
        signals = self.recorder.signals(self, k_last + 1) if self.recorder else {}
        return RunResult(signals=signals, status=status, events=list(self.events),
                         scheme=self.scheme, order=list(self.order), step=self.h, start=self.t0,
                         end_time=t_end, steps=max(k_last, 0), message=message,
                         log=self.log_path, ssp=self.ssp_path,
                         fmu_time=self.fmu_time if self.profile else None, loop_cpu=loop_cpu,
                         parameters={f"{c}.{v}": val for c, vs in self.values.items()
                                     for v, val in vs.items()})

    def _teardown(self, failed: dict[str, int]) -> None:
        for p in self.plans:
            inst = p.inst
            st = failed.get(p.name, 0)
            if inst.component is None:
                continue
            if st >= 4:
                # fmi2Fatal: no further call is allowed on the instance, not even free
                inst.component = None
                inst.slave = None
                continue
            if st < 3:
                try:
                    inst.slave.fmi2Terminate(inst.component)
                except Exception:
                    pass


def _scenario_dict(sc: Scenario) -> dict:
    d = asdict(sc)
    for key in ("text", "file", "parameter_lines"):
        d.pop(key, None)
    return d


def _versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    from .. import __version__

    out = {"verifier": __version__, "python": sys.version.split()[0],
           "platform": f"{_platform.system()}-{_platform.machine()}"}
    for pkg in ("fmpy", "numpy", "mcap", "lxml", "pint", "PyYAML", "zstandard"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def _a(word: str) -> str:
    return ("an " if word[:1] in "aeiou" else "a ") + word
