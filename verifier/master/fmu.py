"""One FMU instance as the master drives it: model description checks, capability flags,
the raw ctypes entry points for the step loop, and a logger that keeps the FMU's messages.

The description comes from the project's reader (:mod:`verifier.system.fmu_description`,
cached by the FMU's SHA-256) and the library is loaded by :mod:`verifier.master.fmi2_library`,
which declares the C signatures; the hot loop then calls the ctypes functions directly with
value-reference and value arrays prepared once, so no Python lists are built per step and
every status code is checked by the master itself.
"""

from __future__ import annotations

import ctypes
import itertools
import os
import shutil
from collections import deque
from pathlib import Path

from .. import crash
from ..errors import InputError, ToolError
from ..system.fmu_description import DescriptionError, hash_and_describe, sha256
from ..system.variables import VariableRecord
from .fmi2_library import (PLATFORM, CallbackFunctions, Fmi2Library, LoggerType,
                           add_logger_proxy, extract, fmi2CoSimulation, memory_callbacks)
from .status import FmiStatus

__all__ = ["FMUInstance", "FMUStatusError", "VariableRecord", "sha256"]

SUPPORTED_TYPES = ("Real", "Integer", "Boolean")
#: fmi2StatusKind values (fmi2FunctionTypes.h)
FMI2_LAST_SUCCESSFUL_TIME = 2
FMI2_TERMINATED = 3

# fmpy's logger proxy (it formats the printf-style message, which ctypes cannot) keeps ONE
# Python logger per process: the one of the latest fmi2Instantiate. So every instance gets
# the same logger, below, and a message is routed to its instance by the
# ``componentEnvironment`` pointer, a number unique to each instance.
_LOG_TARGETS: dict[int, deque] = {}
#: the next componentEnvironment number: campaign workers instantiate FMUs in several
#: threads, and ``next()`` of an itertools.count is one C call, which the GIL does not
#: interleave, so no two instances get the same number (a read-then-increment of a list
#: item could, and their messages would go to one instance)
_ENV_NUMBERS = itertools.count(1)


def _route_message(env, instance, status, category, message):
    target = _LOG_TARGETS.get(env or 0)
    if target is not None:
        target.append((int(status), message.decode("utf-8", "replace") if message else ""))


_LOGGER = LoggerType(_route_message)


def settable_before_initialization(v) -> bool:
    """Whether variable record ``v`` may be given a value before initialization (FMI 2.0,
    table 4.2.4 and section 2.2.7): parameters and inputs, and the start value of any other
    non-constant variable whose ``initial`` is ``exact`` or ``approx`` (an output or state
    such as VanDerPol's ``x0``, as FMPy's ``start_values`` sets it)."""
    if v.variability == "constant":
        return False
    if v.causality in ("parameter", "input"):
        return v.initial != "calculated"
    return v.causality in ("output", "local") and v.initial in ("exact", "approx")


class FMUInstance:
    """A co-simulation FMU instance named ``name`` loaded from ``fmu_path``.

    Raises :class:`InputError` (naming ``where``, e.g. the SSD element) when the FMU is not
    usable: not FMI 2.0, no co-simulation interface, no binary for this platform, needs an
    external tool.
    """

    def __init__(self, name: str, fmu_path: str | Path, *, where: str = "",
                 unzip_dir: str | Path | None = None):
        self.name = name
        self.path = Path(fmu_path)
        self.where = where
        label = f"{where}: component '{name}'" if where else f"component '{name}'"
        try:
            self.sha256, md = hash_and_describe(self.path)
        except (DescriptionError, OSError) as exc:
            raise InputError(f"{label}: cannot read {self.path.name}: {exc}") from None
        cs = md.coSimulation
        if cs is None:
            raise InputError(f"{label}: {self.path.name} has no co-simulation interface "
                             "(model exchange is not supported)")
        if cs.needsExecutionTool:
            raise InputError(f"{label}: {self.path.name} needs an external execution tool "
                             "(needsExecutionTool=true), which this master cannot provide")
        if PLATFORM not in md.platforms:
            raise InputError(f"{label}: {self.path.name} has no binary for {PLATFORM}")
        self.md = md
        self.cs = cs
        #: name -> VariableRecord: the one record the checks, plan and log use (read only)
        self.variables = md.variables
        self.units = md.units
        self.stateful = len(md.derivatives) > 0
        self._unzip_root = Path(unzip_dir) if unzip_dir else None
        self.unzip_dir: str | None = None
        self.slave: Fmi2Library | None = None
        self.component = None
        self.messages: deque[tuple[int, str]] = deque(maxlen=50)
        self.worst_status = FmiStatus.OK

    # -- structure -----------------------------------------------------------------------
    def outputs(self) -> list:
        """The output variables of a supported type (Real, Integer, Boolean), in model
        description order."""
        return [v for v in self.variables.values() if v.causality == "output"
                and v.type in SUPPORTED_TYPES]

    def inputs(self) -> list:
        """The input variables of a supported type (Real, Integer, Boolean), in model description
        order."""
        return [v for v in self.variables.values() if v.causality == "input"
                and v.type in SUPPORTED_TYPES]

    def initial_dependencies(self) -> dict[str, list[str] | None]:
        """Output name -> names of the inputs it depends on in initialization mode
        (``None`` = the ``dependencies`` attribute is missing: depends on all inputs)."""
        out: dict[str, list[str] | None] = {}
        inputs = {v.name for v in self.inputs()}
        for u in self.md.initialUnknowns:
            if u.variable.causality != "output":
                continue
            if u.dependencies is None:
                out[u.variable.name] = None
            else:
                out[u.variable.name] = [d.name for d in u.dependencies if d.name in inputs]
        return out

    # -- lifecycle -----------------------------------------------------------------------
    def load(self) -> None:
        """Unpacks the FMU and loads its library (crash reports then name this component);
        raises ToolError when it cannot."""
        if self._unzip_root is None:
            import tempfile
            root = Path(tempfile.mkdtemp(prefix="fmu-"))
        else:
            root = self._unzip_root
        target = root / self.name
        try:
            self.unzip_dir = extract(self.path, target)
            self.slave = Fmi2Library(self.unzip_dir, self.cs.modelIdentifier)
        except Exception as exc:
            raise ToolError(f"component '{self.name}': cannot load {self.path.name}: {exc}") \
                from None
        # a crash inside this FMU's library is reported naming this component
        folder = os.path.abspath(self.unzip_dir)
        self._crash_slots = [crash.register(self.name, p)
                             for p in dict.fromkeys((folder, os.path.realpath(folder)))]
        self.bind_entry_points()

    def bind_entry_points(self) -> None:
        """The raw ctypes entry points the loops call (again after a profiled run, whose
        timing wrappers replace them on the instance)."""
        dll = self.slave.dll
        # the raw entry points; Fmi2Library has set their argtypes/restype
        self.f_doStep = dll.fmi2DoStep
        self.f_getReal, self.f_setReal = dll.fmi2GetReal, dll.fmi2SetReal
        self.f_getInteger, self.f_setInteger = dll.fmi2GetInteger, dll.fmi2SetInteger
        self.f_getBoolean, self.f_setBoolean = dll.fmi2GetBoolean, dll.fmi2SetBoolean

    def instantiate(self) -> None:
        """Instantiates the FMU with a logger that keeps its messages in ``messages``. An
        instance kept by :mod:`verifier.master.pool` is instantiated already (and was reset
        by :meth:`reset`): nothing to do."""
        if self.component is not None:
            return
        env = next(_ENV_NUMBERS)
        _LOG_TARGETS[env] = self.messages
        self._env = env
        cb = CallbackFunctions()
        cb.logger = _LOGGER
        cb.componentEnvironment = env
        cb.allocateMemory, cb.freeMemory = memory_callbacks()
        try:
            add_logger_proxy(cb)
        except OSError as exc:
            raise ToolError(f"component '{self.name}': {exc}") from None
        self._callbacks = cb
        resource = Path(self.unzip_dir, "resources").as_uri()
        comp = self.slave.fmi2Instantiate(self.name.encode(), fmi2CoSimulation,
                                          self.md.guid.encode(), resource.encode(),
                                          ctypes.byref(cb), 0, 0)
        if not comp:
            raise ToolError(f"component '{self.name}': fmi2Instantiate failed"
                            f"{self.last_message()}")
        self.component = comp
        self.slave.component = comp
        self.slave.callbacks = cb

    def reset(self, restore=()) -> bool:
        """Back to the state of a new instance for the next run: ``fmi2Reset`` (FMI 2.0
        section 2.1.6: the instance as after ``fmi2Instantiate``, every variable at its start
        value), then the start values of the variables in ``restore`` (those the last run
        set) set again from the model description, so an FMU whose reset forgets a value
        still starts the next run as a new instance would. Messages and the worst status are
        cleared. False (and the instance must be freed) when a call does not return fmi2OK."""
        if self.slave is None or self.component is None:
            return False
        if self.slave.dll.fmi2Reset(self.component) != FmiStatus.OK:
            return False
        self.bind_entry_points()
        by_type: dict[str, list] = {"Real": [], "Integer": [], "Boolean": []}
        for name in restore:
            v = self.variables.get(name)
            if v is None or v.start is None or v.type not in by_type \
                    or not settable_before_initialization(v):
                continue
            by_type[v.type].append((v.valueReference, _start_value(v)))
        for t, setf, ct in (("Real", self.f_setReal, ctypes.c_double),
                            ("Integer", self.f_setInteger, ctypes.c_int),
                            ("Boolean", self.f_setBoolean, ctypes.c_int)):
            items = by_type[t]
            if items:
                vrs = (ctypes.c_uint * len(items))(*[vr for vr, _ in items])
                vals = (ct * len(items))(*[x for _, x in items])
                if setf(self.component, vrs, len(items), vals) != FmiStatus.OK:
                    return False
        self.messages.clear()
        self.worst_status = FmiStatus.OK
        return True

    def last_message(self) -> str:
        """``": text"`` of the FMU's latest messages of Discard or worse (the model's reason
        and the glue's summary), else of the latest message, else ``""``."""
        bad = [text for status, text in self.messages if status >= FmiStatus.DISCARD][-2:]
        if bad:
            return ": " + "; ".join(bad)
        return f": {self.messages[-1][1]}" if self.messages else ""

    def call(self, what: str, status: int) -> FmiStatus:
        """Check the status of a non-hot-path call; raise FMUStatusError above Warning."""
        status = FmiStatus(status)
        if status > self.worst_status:
            self.worst_status = status
        if status > FmiStatus.WARNING:
            raise FMUStatusError(self.name, what, status, self.last_message().lstrip(": "))
        return status

    def terminated_at(self) -> float | None:
        """After a call returned fmi2Discard: the time the FMU reached when it asked to end
        the simulation (``fmi2GetBooleanStatus(fmi2Terminated)`` true; the time from
        ``fmi2GetRealStatus(fmi2LastSuccessfulTime)``, or None when it cannot say), else
        ``False``. FMI 2.0 section 4.2.3: Discard with fmi2Terminated means the FMU is done,
        not that it failed."""
        dll = self.slave.dll
        flag = ctypes.c_int(0)
        try:
            st = dll.fmi2GetBooleanStatus(self.component, FMI2_TERMINATED, ctypes.byref(flag))
        except Exception:
            return False
        if st != FmiStatus.OK or not flag.value:
            return False
        t = ctypes.c_double(0.0)
        try:
            st = dll.fmi2GetRealStatus(self.component, FMI2_LAST_SUCCESSFUL_TIME,
                                       ctypes.byref(t))
        except Exception:
            return None
        return t.value if st == FmiStatus.OK else None

    def free(self) -> None:
        """Frees the instance, unloads the library (errors ignored) and removes the unpacked
        folder it made; safe to call twice."""
        if self.slave is not None:
            try:
                if self.component:
                    self.slave.fmi2FreeInstance(self.component)
            except Exception:
                pass
            try:
                self.slave.freeLibrary()
            except Exception:
                pass
            self.slave = None
            self.component = None
        for slot in getattr(self, "_crash_slots", ()):
            crash.unregister(slot)
        self._crash_slots = []
        _LOG_TARGETS.pop(getattr(self, "_env", 0), None)
        if self.unzip_dir and self._unzip_root is None:
            shutil.rmtree(Path(self.unzip_dir).parent, ignore_errors=True)


def _start_value(v):
    """The model description's start value of ``v`` as the C type takes it."""
    if v.type == "Real":
        return float(v.start)
    if v.type == "Boolean":
        return 1 if str(v.start).strip().lower() in ("true", "1") else 0
    return int(v.start)


class FMUStatusError(Exception):
    """An FMU returned Discard, Error or Fatal."""

    def __init__(self, component: str, function: str, status: int, message: str = ""):
        self.component = component
        self.function = function
        self.status = FmiStatus(status)
        self.message = message
        text = f"{component}: {function} returned {self.status.fmi_name}"
        super().__init__(text + (f" ({message})" if message else ""))
