"""Shared helpers of the FMU tests: one build per test session and a thin FMI 2.0 driver.

The FMUs are built once per process (cached) into a temporary folder; every ``test_fmu_*``
module gets them through its ``fmus`` fixture. :class:`Instance` drives one FMU instance with
fmpy's low-level ``FMU2Slave`` and records the logger messages.
"""

from __future__ import annotations

import atexit
import ctypes
import functools
import shutil
import tempfile
import warnings
from pathlib import Path

import fmpy
import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

FMI2_OK, FMI2_WARNING, FMI2_DISCARD, FMI2_ERROR = 0, 1, 2, 3


@functools.lru_cache(maxsize=None)
def built_fmus() -> tuple[dict[str, Path], tuple[str, ...]]:
    """Build all FMUs (nominal vehicle, design from verifier.design) once per process.

    Returns the paths and the compiler diagnostics that were emitted.
    """
    from verifier.fmubuild import build_fmus

    out = Path(tempfile.mkdtemp(prefix="fmu-tests-"))
    atexit.register(shutil.rmtree, out, ignore_errors=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        paths = build_fmus(out_dir=out)
    return paths, tuple(str(w.message) for w in caught)


@functools.lru_cache(maxsize=None)
def unpacked(path: Path) -> tuple[str, object]:
    """Extracted folder and model description of an FMU (cached)."""
    md = fmpy.read_model_description(str(path))
    folder = fmpy.extract(str(path))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    return folder, md


class Instance:
    """One FMU instance. ``set``/``get`` take variable names; statuses raise FMICallException
    (``.status``) as in fmpy, unless called through :meth:`status_of`."""

    def __init__(self, path: Path, name: str = "instance", logging: bool = False):
        self.folder, self.md = unpacked(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[tuple[int, str, str]] = []
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        libc = ctypes.CDLL(None)
        libc.calloc.restype = ctypes.c_void_p
        libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
        libc.free.argtypes = [ctypes.c_void_p]
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(libc.calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(libc.free)
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.folder,
                               modelIdentifier=self.md.coSimulation.modelIdentifier,
                               instanceName=name)
        self.slave.instantiate(callbacks=self._callbacks, loggingOn=logging)
        self.time = 0.0

    def _log(self, env, instance, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    # -- variables -------------------------------------------------------------------------
    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def set(self, **values) -> None:
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.slave.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.slave.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.slave.setBoolean([v.valueReference], [bool(value)])
            else:
                raise TypeError(name)

    def get(self, name: str):
        v = self.vars[name]
        if v.type == "Real":
            return self.slave.getReal([v.valueReference])[0]
        if v.type == "Integer":
            return self.slave.getInteger([v.valueReference])[0]
        return bool(self.slave.getBoolean([v.valueReference])[0])

    # -- life cycle ------------------------------------------------------------------------
    def init(self, start_time: float = 0.0, **values) -> "Instance":
        self.slave.setupExperiment(startTime=start_time)
        self.set(**values)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self.time = start_time
        return self

    def step(self, h: float) -> None:
        self.slave.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def run(self, names, n_steps: int, h: float, inputs=None) -> dict[str, np.ndarray]:
        """Record ``names`` at the start time and after each of ``n_steps`` steps.

        ``inputs(k, t)`` (optional) returns a dict of input values set before step k.
        """
        rec = {n: [self.get(n)] for n in names}
        t = [self.time]
        for k in range(n_steps):
            if inputs is not None:
                self.set(**inputs(k, self.time))
            self.step(h)
            t.append(self.time)
            for n in names:
                rec[n].append(self.get(n))
        out = {n: np.array(v) for n, v in rec.items()}
        out["time"] = np.array(t)
        return out

    def status_of(self, fn: str, *args) -> int:
        """Call the raw fmi2 function ``fn`` with the component and return its status."""
        try:
            return getattr(self.slave, fn)(self.slave.component, *args)
        except FMICallException as exc:
            return exc.status

    def errors(self) -> list[str]:
        return [m for s, _, m in self.messages if s >= FMI2_ERROR]

    def close(self) -> None:
        try:
            self.slave.terminate()
        except FMICallException:
            pass
        self.slave.freeInstance()



def run_fresh(path: Path, name: str, names, n_steps: int, h: float, inputs=None, /,
              **start) -> dict[str, np.ndarray]:
    """:meth:`Instance.run` of a new instance ``name`` of the FMU at ``path``, initialised with
    the ``start`` values, closed afterwards (the FMU tests' one-shot run)."""
    inst = Instance(path, name)
    try:
        inst.init(**start)
        return inst.run(names, n_steps, h, inputs)
    finally:
        inst.close()

def test_build_emits_no_compiler_diagnostics():
    paths, diagnostics = built_fmus()
    assert set(paths) == {"Plant", "Sensors", "Controller", "Scenario", "PlantHiFi"}
    assert diagnostics == ()
