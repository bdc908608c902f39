"""An FMI 2.0 co-simulation library loaded with ctypes: the C signatures of the functions
the master calls, the callbacks structure, and the unpacking of the FMU.

This replaces fmpy's ``FMU2Slave`` on the run path (importing fmpy costs about 60 ms of CPU
at every start of ``verify simulate``). What it keeps of fmpy is its compiled logger proxy
(``fmpy/logging/<platform>/logging.so``), loaded by its path without importing fmpy's
Python code: an FMU's logger is variadic (printf-style), which a ctypes callback cannot
receive, and the proxy formats the message in C before it calls the Python logger.

The wrappers return the FMI status and never raise on it: the master checks every status
itself (:meth:`verifier.master.fmu.FMUInstance.call`) and names the component and function.
"""

from __future__ import annotations

import ctypes
import importlib.util
import os
import sys
import zipfile
from ctypes import CFUNCTYPE, POINTER, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path

__all__ = ["PLATFORM", "SHARED_LIBRARY_EXTENSION", "CallbackFunctions", "Fmi2Library",
           "LoggerType", "add_logger_proxy", "extract", "memory_callbacks"]

fmi2Status = c_int
fmi2CoSimulation = 1


def _platform_names() -> tuple[str, str]:
    """(FMI 2.0 platform folder under ``binaries/``, shared library extension)."""
    if sys.platform.startswith("win"):
        system, ext = "win", ".dll"
    elif sys.platform.startswith("darwin"):
        system, ext = "darwin", ".dylib"
    else:
        system, ext = "linux", ".so"
    bits = "64" if sys.maxsize > 2 ** 32 else "32"
    return system + bits, ext


PLATFORM, SHARED_LIBRARY_EXTENSION = _platform_names()

LoggerType = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p)
AllocateType = CFUNCTYPE(c_void_p, c_size_t, c_size_t)
FreeType = CFUNCTYPE(None, c_void_p)
StepFinishedType = CFUNCTYPE(None, c_void_p, c_int)


class CallbackFunctions(ctypes.Structure):
    """``fmi2CallbackFunctions`` (fmi2FunctionTypes.h)."""

    _fields_ = [("logger", LoggerType), ("allocateMemory", AllocateType),
                ("freeMemory", FreeType), ("stepFinished", StepFinishedType),
                ("componentEnvironment", c_void_p)]


_GET_SET = [c_void_p, POINTER(c_uint), c_size_t]
#: function -> (argtypes, restype) of the FMI 2.0 functions the master calls
SIGNATURES = {
    "fmi2Instantiate": ([c_char_p, c_int, c_char_p, c_char_p, POINTER(CallbackFunctions),
                         c_int, c_int], c_void_p),
    "fmi2FreeInstance": ([c_void_p], None),
    "fmi2SetupExperiment": ([c_void_p, c_int, c_double, c_double, c_int, c_double],
                            fmi2Status),
    "fmi2EnterInitializationMode": ([c_void_p], fmi2Status),
    "fmi2ExitInitializationMode": ([c_void_p], fmi2Status),
    "fmi2Terminate": ([c_void_p], fmi2Status),
    "fmi2Reset": ([c_void_p], fmi2Status),
    "fmi2GetReal": (_GET_SET + [POINTER(c_double)], fmi2Status),
    "fmi2GetInteger": (_GET_SET + [POINTER(c_int)], fmi2Status),
    "fmi2GetBoolean": (_GET_SET + [POINTER(c_int)], fmi2Status),
    "fmi2SetReal": (_GET_SET + [POINTER(c_double)], fmi2Status),
    "fmi2SetInteger": (_GET_SET + [POINTER(c_int)], fmi2Status),
    "fmi2SetBoolean": (_GET_SET + [POINTER(c_int)], fmi2Status),
    "fmi2DoStep": ([c_void_p, c_double, c_double, c_int], fmi2Status),
    "fmi2GetBooleanStatus": ([c_void_p, c_int, POINTER(c_int)], fmi2Status),
    "fmi2GetRealStatus": ([c_void_p, c_int, POINTER(c_double)], fmi2Status),
}
#: the functions every FMI 2.0 co-simulation library must export (the status queries are
#: optional in use: the master asks them only after fmi2Discard)
_REQUIRED = tuple(k for k in SIGNATURES if not k.endswith("Status"))


class Fmi2Library:
    """The library ``binaries/<platform>/<model_identifier><ext>`` of the FMU unpacked in
    ``folder``, its functions declared (``dll``). Raises OSError when it cannot be loaded
    and LookupError when a required function is missing."""

    def __init__(self, folder: str | Path, model_identifier: str):
        lib_dir = os.path.abspath(os.path.join(folder, "binaries", PLATFORM))
        path = os.path.join(lib_dir, model_identifier + SHARED_LIBRARY_EXTENSION)
        if not os.path.isfile(path):
            raise OSError(f"cannot find shared library {path}")
        # The library's own dependencies next to it are found without changing anything
        # process-wide (fmpy changes the working folder; os.add_dll_directory, too, adds to
        # the whole process's search path): on Windows, ctypes (3.8+) loads a path with
        # LOAD_LIBRARY_SEARCH_DLL_LOAD_DIR, which searches the DLL's own folder; elsewhere
        # the dynamic loader follows the library's RPATH.
        self.dll = ctypes.CDLL(path)
        for name, (argtypes, restype) in SIGNATURES.items():
            try:
                f = getattr(self.dll, name)
            except AttributeError:
                if name in _REQUIRED:
                    self.freeLibrary()   # nothing else holds the handle: no leak per try
                    raise LookupError(f"the library exports no {name}") from None
                continue
            f.argtypes, f.restype = argtypes, restype
        self.component = None
        self.callbacks = None

    # the calls outside the loop, under their C names (arguments as in fmi2Functions.h)
    def fmi2Instantiate(self, *args):
        """``fmi2Instantiate``: the component pointer (an int), or None when it failed."""
        return self.dll.fmi2Instantiate(*args)

    def fmi2SetupExperiment(self, *args) -> int:
        """``fmi2SetupExperiment``: its status."""
        return self.dll.fmi2SetupExperiment(*args)

    def fmi2EnterInitializationMode(self, c) -> int:
        """``fmi2EnterInitializationMode``: its status."""
        return self.dll.fmi2EnterInitializationMode(c)

    def fmi2ExitInitializationMode(self, c) -> int:
        """``fmi2ExitInitializationMode``: its status."""
        return self.dll.fmi2ExitInitializationMode(c)

    def fmi2Terminate(self, c) -> int:
        """``fmi2Terminate``: its status."""
        return self.dll.fmi2Terminate(c)

    def fmi2FreeInstance(self, c) -> None:
        """``fmi2FreeInstance``."""
        self.dll.fmi2FreeInstance(c)

    def freeLibrary(self) -> None:
        """Unloads the library (``dlclose`` / ``FreeLibrary``); no call may follow."""
        handle = self.dll._handle
        if sys.platform.startswith("win"):
            ctypes.windll.kernel32.FreeLibrary(c_void_p(handle))
        else:
            _libc().dlclose(c_void_p(handle))


def extract(fmu: str | Path, target: str | Path) -> str:
    """Unpacks the FMU file into folder ``target`` (made) and returns it. The ``sources/``
    and ``documentation/`` folders are left out: a run needs the binary, the resources and
    the description. A member whose name would land outside ``target`` is refused
    (ValueError)."""
    target = os.path.abspath(target)
    os.makedirs(target, exist_ok=True)
    with zipfile.ZipFile(fmu) as z:
        for info in z.infolist():
            name = info.filename
            if name.startswith(("sources/", "documentation/")):
                continue
            dest = os.path.abspath(os.path.join(target, name))
            if dest != target and not dest.startswith(target + os.sep):
                raise ValueError(f"member {name!r} lies outside the FMU")
            z.extract(info, target)
    return target


def _libc():
    libc = getattr(_libc, "lib", None)
    if libc is None:
        libc = ctypes.cdll.msvcrt if sys.platform.startswith("win") else ctypes.CDLL(None)
        libc.calloc.argtypes, libc.calloc.restype = [c_size_t, c_size_t], c_void_p
        libc.free.argtypes, libc.free.restype = [c_void_p], None
        if hasattr(libc, "dlclose"):
            libc.dlclose.argtypes, libc.dlclose.restype = [c_void_p], c_int
        _libc.lib = libc
    return libc


def memory_callbacks() -> tuple:
    """(allocateMemory, freeMemory) for the callbacks structure: the C library's ``calloc``
    and ``free`` themselves (by address, so an FMU's allocation never enters Python)."""
    libc = _libc()
    return (AllocateType(ctypes.cast(libc.calloc, c_void_p).value),
            FreeType(ctypes.cast(libc.free, c_void_p).value))


def _proxy_library():
    lib = getattr(_proxy_library, "lib", None)
    if lib is None:
        spec = importlib.util.find_spec("fmpy")   # finds the package, does not import it
        if spec is None or not spec.submodule_search_locations:
            raise OSError("fmpy is not installed (its logger proxy formats FMU messages)")
        # fmpy names its folders as FMI 2.0 does: linux64, darwin64, win64
        folder = Path(list(spec.submodule_search_locations)[0], "logging", PLATFORM)
        lib = ctypes.CDLL(str(folder / ("logging" + SHARED_LIBRARY_EXTENSION)))
        lib.addLoggerProxy.argtypes, lib.addLoggerProxy.restype = [c_void_p], None
        _proxy_library.lib = lib
    return lib


def add_logger_proxy(callbacks: CallbackFunctions) -> None:
    """Puts fmpy's C logger proxy in ``callbacks.logger``; the proxy formats each message
    and passes it to the logger that was there (one per process: the latest given)."""
    _proxy_library().addLoggerProxy(ctypes.byref(callbacks))
