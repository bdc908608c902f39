"""``simulate()``: load the system, check it, initialise, run the fixed-step loop, log.

Order of work, so that bad input never leaves a log behind: read the SSP, load every FMU's
model description, check connections (names, causality, types, units) and parameter
overrides (names with did-you-mean, types, units), derive the scheme's order - only then open
the log and instantiate the FMUs.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..scenario import Scenario, load_scenario_file, override_value
from ..system.closed_loop import default_ssp, model_parameters, run_model_values
from ..system.closed_loop import stop_outputs as closed_loop_stop_outputs
from ..system.ssp_read import read_ssp
from ..tempdirs import run_dir
from ..timegrid import time_grid
from . import pool
from .algorithm import _kernel_choice, _Run
from .checks import check_capabilities, check_connections, collect_parameters
from .fmu import FMUInstance
from .graph import initialization_order
from .observers import LogObserver, Recorder
from .plan import init_graph, make_plan, stop_flag
from .result import RunResult
from .schemes import scheme_named
from .status import RunStatus

__all__ = ["simulate", "RunResult", "default_ssp", "model_parameters", "MAX_RECORD_BYTES"]

#: largest in-memory record of a run (``record=True``) [bytes]
MAX_RECORD_BYTES = 2 * 2 ** 30

# ------------------------------------------------------------------------------------------
# the run


def simulate(scenario: Scenario | str | Path | None = None, *, ssp: str | Path | None = None,
             log: str | Path | None = None, scheme: str | None = None,
             order: list[str] | str | None = None, parameters: dict[str, Any] | None = None,
             step: float | None = None, duration: float | None = None, vehicle=None,
             design=None, record: bool = True, profile: bool = False,
             stop_on_fallen: bool = True, work_dir: str | Path | None = None,
             kernel: str | None = None, observers=None, stop_when=None) -> RunResult:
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
        memory stays constant - use it with ``log`` when only the log is wanted.
    profile : bool
        Measure the wall time spent inside FMU calls (``RunResult.fmu_time``).
    stop_on_fallen : bool
        Stop when the closed loop's declared stop output (``plant.fallen``,
        :data:`verifier.system.closed_loop.STOP_OUTPUTS`) becomes true (status and event
        ``fallen``). Ignored when ``stop_when`` is given.
    stop_when : ``"component.variable"``, a list of one, or a dict, optional
        The Boolean output that ends the run cleanly after the step where it becomes true
        (status ``stopped``; a dict maps it to its (status, reason)).
    work_dir : path, optional
        Where the run unpacks its SSP and FMUs (default: a temporary folder); given: no reuse.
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
    tmp = run_dir(work_dir)
    insts: dict[str, FMUInstance] = {}
    held: dict[str, Any] = {"reuse": work_dir is None}  # the pool's lease, and the run
    result = None
    try:
        run = held["run"] = _prepare(
            scenario, scenario_given, ssp_path, tmp, insts, held, log=log, scheme=scheme,
            order=order, parameters=parameters, step=step, duration=duration,
            vehicle=vehicle, design=design, record=record, profile=profile,
            stop_on_fallen=stop_on_fallen, kernel=kernel, observers=observers,
            stop_when=stop_when)
        result = run.execute()
        result.wall_time = time.perf_counter() - t_wall
        return result
    finally:
        if held.get("lease") is not None:
            run = held.get("run")
            pool.release(held["lease"], run.values if run is not None else None, result)
        else:
            for inst in insts.values():
                inst.free()
        shutil.rmtree(tmp, ignore_errors=True)


def _prepare(scenario, scenario_given, ssp_path, tmp, insts, held, *, log, scheme, order,
             parameters, step, duration, vehicle, design, record, profile, stop_on_fallen,
             kernel, observers, stop_when) -> _Run:
    """Everything before the first FMU call of :func:`simulate`: read and check the system,
    the values and the plan, load the FMUs (into ``insts``, freed by the caller, or taken
    from :mod:`verifier.master.pool` under ``held["lease"]``, given back by the caller) and
    attach the observers."""
    lease = held["lease"] = pool.acquire(ssp_path, lambda folder: read_ssp(
        ssp_path, folder)) if held["reuse"] else None
    system = lease.system if lease is not None else read_ssp(ssp_path, tmp / "ssp")
    if not system.components:
        raise InputError("the system has no components", file=str(ssp_path))
    if duration is None and not scenario_given and system.stop_time is not None:
        duration = system.stop_time - (system.start_time or 0.0)
    h, n = _time_grid(float(step) if step is not None else scenario.step,
                      float(duration) if duration is not None else scenario.duration)
    chosen = scheme_named(scheme if scheme is not None else scenario.scheme)

    insts.update(pool.instances(lease) if lease is not None
                 else _instances(system, tmp / "fmu"))
    check_capabilities(insts)
    connections = check_connections(system, insts)
    model_values = run_model_values(insts, _settings(scenario, parameters), vehicle, design)
    values = collect_parameters(system, insts, scenario, parameters, model_values,
                                 implicit=scenario_given)

    comp_order, cut, plans, init_order = _plan(system, insts, connections, chosen, order)
    stop = stop_flag(plans, _stop_outputs(stop_when, stop_on_fallen, insts))
    if record:
        _check_record_size(n, plans)
    for inst in insts.values():
        if inst.slave is None:   # a kept instance is loaded already
            inst.load()
    kernel = _ready_kernel(kernel)
    recorder = Recorder() if record else None
    attached = _observers(recorder, log, observers, kernel)
    run = _Run(scenario, system, ssp_path, insts, plans, comp_order, cut, chosen.name, h,
               scenario.start, n, values, init_order, connections, attached, stop,
               profile, kernel=kernel, log_path=Path(log) if log is not None else None,
               recorder=recorder)
    run.explicit = [*scenario.parameters, *(k for k in (parameters or {})
                                            if k not in scenario.parameters)]
    return run


def _settings(scenario: Scenario, overrides) -> dict[str, Any]:
    """``component.variable`` -> SI value of every parameter the run sets: the scenario's
    parameters, then the overrides (None for an override that cannot be read; it is reported
    with its field when the values are applied)."""
    out: dict[str, Any] = dict(scenario.parameters)
    for key, raw in (overrides or {}).items():
        try:
            out[key] = override_value(raw)[0]
        except ValueError:
            out[key] = None
    return out


def _instances(system, unzip_dir: Path) -> dict[str, FMUInstance]:
    """The FMU of each component, its model description read (not loaded)."""
    return {name: FMUInstance(name, comp.fmu_path, where=comp.where, unzip_dir=unzip_dir)
            for name, comp in system.components.items()}


def _ready_kernel(kernel: str | None) -> str:
    kernel = _kernel_choice(kernel)
    if kernel == "c":
        from .kernel import load
        load()   # built (once per machine) before the log is opened
    return kernel


def _observers(recorder, log, observers, kernel: str) -> list:
    """The run's observers: the log writer first, then the recorder, then the caller's. The
    Python reference loop's log is filled by the reference (NumPy) record fill, the compiled
    kernel's by the compiled one: the test comparing the two loops' logs compares both."""
    attached = ([recorder] if recorder else []) + list(observers or ())
    if log is not None:
        from ..log.writer import LogWriter   # a run without a log does not import it

        fill = "numpy" if kernel == "python" else "c"
        attached.insert(0, LogObserver(LogWriter(log, fill=fill)))
    return attached


def _time_grid(h: float, dur: float) -> tuple[float, int]:
    """(step, number of steps) of a run of ``dur`` seconds at step ``h``, checked by the
    rules the scenario parser uses too (:mod:`verifier.timegrid`), for ``simulate()``'s
    own ``step``/``duration`` arguments and an SSP's stop time, which bypass the parser."""
    return time_grid(h, dur, lambda key, message: InputError(message, field=key))


def _plan(system, insts, connections, scheme, order):
    """(order, cut, plans, initialization order) of the run under ``scheme``."""
    names = list(system.components)
    edges = [(c.start_element, c.end_element) for c, *_ in connections]
    comp_order, cut = scheme.order(names, edges, [c for c in names if insts[c].stateful],
                                   order)
    plans = make_plan(comp_order, insts, connections, scheme, cut)
    init_nodes, init_deps = init_graph(plans, insts, connections)
    return comp_order, cut, plans, initialization_order(init_nodes, init_deps)


def _stop_outputs(stop_when, stop_on_fallen: bool, insts) -> dict:
    """``simulate``'s ``stop_when`` as ``{component.variable: (status, reason)}``."""
    if stop_when is None:
        return closed_loop_stop_outputs(insts) if stop_on_fallen else {}
    if isinstance(stop_when, dict):
        return stop_when
    return {name: (RunStatus.STOPPED, "") for name in ([stop_when] if isinstance(
        stop_when, str) else stop_when)}


def _check_record_size(n: int, plans) -> None:
    need = (n + 1) * sum(p.row_bytes() for p in plans)
    if need > MAX_RECORD_BYTES:
        raise InputError(
            f"keeping all {n + 1} communication points in memory would need "
            f"{need / 2 ** 30:.1f} GiB; run with record=False and a log (the log "
            "streams to disk), or a shorter run or longer step", field="duration")


def _resolve_scenario(scenario) -> Scenario:
    if scenario is None:
        return Scenario()
    if isinstance(scenario, Scenario):
        return scenario
    return load_scenario_file(scenario)
