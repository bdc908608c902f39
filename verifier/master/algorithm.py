"""The algorithm of a run: the plan (buffers and routes in the scheme's order), the
initialization, and the stepping by the selected kernel, chunk by chunk, with the observers
(:mod:`verifier.master.observers`) watching.

The stop condition is a declared Boolean output (``stop_outputs``: ``component.variable`` ->
(status, reason)): the run ends cleanly after the step where it becomes true. An observer may
also ask the run to stop (:meth:`_Run.request_stop`, the early stop of a run that is only
evaluated): it ends cleanly at the end of the chunk it watched, with status ``decided``.
"""

from __future__ import annotations

import ctypes
import platform as _platform
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..log.data import Event
from ..names import did_you_mean
from ..scenario import Scenario
from .fmu import FMUInstance, FMUStatusError, sha256
from .loop import StepFailure, run_steps
from .result import RunResult
from .status import FmiStatus, RunStatus

#: communication points per chunk handed to the observers
CHUNK_STEPS = 1024
KERNELS = ("c", "python")
KERNEL_ENV = "VERIFIER_KERNEL"
#: fmi2Warning events recorded per run (the rest are counted only)
MAX_WARNING_EVENTS = 20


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
        self.stop_reason: str | None = None   #: set by an observer: stop after this chunk
        self.fmu_time = 0.0
        self.by_name = {p.name: p for p in plans}

    # -- events ----------------------------------------------------------------------------
    def event(self, t: float, kind: str, component: str = "", message: str = "") -> None:
        ev = Event(t, str(kind), component, message)
        self.events.append(ev)
        for obs in self.observers:
            obs.event(self, ev)

    def request_stop(self, reason: str) -> None:
        """An observer asks the run to end cleanly after the chunk it is watching (status
        ``decided``; ``reason`` goes into its event)."""
        if self.stop_reason is None:
            self.stop_reason = reason

    def on_warning(self, component: str, function: str, t: float) -> None:
        self.warnings_seen += 1
        if self.warnings_seen <= MAX_WARNING_EVENTS:
            msg = self.insts[component].last_message().lstrip(": ")
            self.event(t, "warning", component, f"{function} returned fmi2Warning"
                       + (f": {msg}" if msg else ""))

    # -- metadata --------------------------------------------------------------------------
    def write_metadata(self, w) -> None:
        from ..log.manifest import RunManifest   # a run without a log imports neither
        from ..log.writer import META_SIGNALS

        sc = self.scenario
        hashes = {name: inst.sha256 for name, inst in self.insts.items()}
        hashes["ssp"] = sha256(self.ssp_path)
        params = {f"{c}.{v}": repr(val) for c, vs in self.values.items()
                  for v, val in sorted(vs.items())}
        w.manifest(RunManifest(
            scheme=self.scheme, step_s=self.h, start_s=self.t0,
            stop_s=self.t0 + self.n * self.h, steps=self.n, seed=sc.seed,
            order=tuple(self.order), cut=tuple(sorted(self.cut or ())), ssp=self.ssp_path.name,
            scenario_file=Path(sc.file).name if sc.file else "", scenario_text=sc.text or "",
            scenario_parsed=_scenario_dict(sc), sha256=hashes, versions=_versions(),
            parameters=params))
        w.metadata(META_SIGNALS, {f"{p.name}.{v.name}": (v.unit or "")
                                  for p in self.plans for v, _ in p.fields()})

    # -- FMI calls outside the loop --------------------------------------------------------
    def _call(self, inst: FMUInstance, what: str, status: int) -> None:
        inst.call(what, status)
        if status == FmiStatus.WARNING:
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
        status, message, k_reached = RunStatus.COMPLETED, "", 0
        failed: dict[str, FmiStatus] = {}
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
            stop_status = self.stop_flag[4] if self.stop_flag is not None else ""
            if self.stop_flag is not None and self.stop_flag[0][self.stop_flag[1]]:
                status = stop_status
            else:
                run = self.stepper()
                while True:
                    k_end = min(k0 + chunk, self.n)
                    try:
                        k_reached = run(k0, k_end)
                    except StepFailure as exc:
                        return self.step_failed(exc, k0, failed, end)
                    if k_reached < k_end:
                        status = stop_status
                    if k_reached < k_end or k_reached == self.n:
                        break
                    self.deliver(k0, k_end - k0)
                    k0 = k_end
                    if self.stop_reason is not None:   # an observer has what it needs
                        status = RunStatus.DECIDED
                        break
            # the last communication point: its start routes, then every component as it is
            t = self.t0 + k_reached * self.h
            for p in self.plans:
                p.route_start()
            for p in self.plans:
                p.capture(k_reached - k0)
            self.deliver(k0, k_reached - k0 + 1)
            if self.stop_flag is not None and status == stop_status:
                _, _, comp, var, kind, reason = self.stop_flag
                message = (f"{comp}.{var} became true at t = {t:.9g} s"
                           + (f": {reason}" if reason else ""))
                self.event(t, kind, comp, message)
            elif status == RunStatus.DECIDED:
                message = f"stopped early at t = {t:.9g} s: {self.stop_reason}"
                self.event(t, RunStatus.DECIDED, "", message)
            return self._finish(status, message, k_reached, failed, end)
        except BaseException as exc:
            end.update({"status": str(RunStatus.ERROR), "message": f"master stopped: {exc!r}"})
            raise
        finally:
            self._teardown(failed)
            for obs in self.observers:
                obs.ended(self, end or {"status": str(RunStatus.ERROR), "message": "unknown"},
                          discard=rejected)

    def step_failed(self, exc: StepFailure, k0: int, failed, end) -> RunResult:
        """The result of a run whose step failed with ``exc`` (chunk from point ``k0``): a
        component that ended the simulation ends it cleanly, anything else stops the run
        with the FMU's status, every component logged up to the failing point."""
        try:
            ended = self.terminated(exc, k0)
        except StepFailure as later:   # failed finishing the step
            ended, exc = None, later
        if ended is not None:
            return self._finish(RunStatus.TERMINATED, ended[1], ended[0], failed, end)
        failed[exc.component] = exc.status
        t = self.t0 + exc.k * self.h
        msg = self.insts[exc.component].last_message().lstrip(": ")
        status = exc.status.run_status
        message = (f"{exc.component}: {exc.function} at t = {t:.9g} s "
                   f"returned {exc.status.fmi_name}" + (f": {msg}" if msg else ""))
        # every component not yet logged at point k is logged as it stands (the start
        # routes of step k are applied already; the failing one was logged before its first
        # call of the step)
        for p in self.plans[exc.position + 1:]:
            p.capture(exc.k - k0)
        self.deliver(k0, exc.k - k0 + 1)
        self.event(t, status, exc.component, message)
        return self._finish(status, message, exc.k, failed, end)

    def terminated(self, exc: StepFailure, k0: int) -> tuple[int, str] | None:
        """(communication point, message) when ``exc`` is an FMU ending the simulation
        (fmi2Discard from fmi2DoStep and fmi2Terminated true): the run ends cleanly there,
        every component logged up to that point (the chunk from point ``k0`` is handed to
        the observers). None for a real failure."""
        from .loop import complete_step

        inst = self.insts[exc.component]
        if exc.status != FmiStatus.DISCARD or exc.function != "fmi2DoStep":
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
        self.event(t, RunStatus.TERMINATED, exc.component, message)
        return k, message

    def rejected_input(self, exc: FMUStatusError) -> InputError:
        """InputError for an FMU that refused its values in initialization, naming the
        values this run set on it and, for one scenario parameter, its file:line."""
        comp = exc.component
        reason = exc.message or f"{exc.function} returned {exc.status.fmi_name}"
        mine = [k for k in self.explicit if k.partition(".")[0] == comp]
        text = (f"{comp} rejected its parameter values at initialization "
                f"({exc.function} returned {exc.status.fmi_name}): {reason}")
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
        end.update({"status": str(status), "message": message, "end_time_s": repr(t_end),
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

    def _teardown(self, failed: dict[str, FmiStatus]) -> None:
        for p in self.plans:
            inst = p.inst
            st = failed.get(p.name, FmiStatus.OK)
            if inst.component is None:
                continue
            if st >= FmiStatus.FATAL:
                # fmi2Fatal: no further call is allowed on the instance, not even free
                inst.component = None
                inst.slave = None
                continue
            if st < FmiStatus.ERROR:   # after fmi2Error only fmi2FreeInstance is allowed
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
    from ..versions import PackageNotFoundError, version   # not importlib.metadata: see there

    from .. import __version__

    out = {"verifier": __version__, "python": sys.version.split()[0],
           "platform": f"{_platform.system()}-{_platform.machine()}"}
    for pkg in ("fmpy", "numpy", "mcap", "lxml", "pint", "PyYAML", "lz4"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "not installed"
    return out


