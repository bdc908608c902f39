"""The compiled stepping kernel: ``kernel.c`` built once per machine and driven by ctypes.

Why a shared library compiled at first use rather than a C extension built at install: the
project already needs a C compiler for its FMUs and has one driver for it
(:mod:`verifier.fmubuild.compiler`); the kernel uses no Python C API, so one binary serves every
Python version, ``pip install -e`` needs no build step, and the library is cached like the
FMUs, in ``~/.cache/balance-verifier/kernel-<key>/`` (:mod:`verifier.fmubuild.cached_library`:
``<key>`` is the SHA-256 of the source, the compiler command and the flags).

:class:`CKernel` runs the same calls as the Python reference loop
(:func:`verifier.master.loop.run_steps`) on the same plan and writes the same chunk rows; the
test suite runs the shipped scenarios both ways and compares the logs byte for byte.

Breadcrumb for crash reports: ``vk_where`` (two C ints, :func:`where`) holds the position in
the order of the component whose FMI call is in progress and the id of the function
(:data:`FUNCTIONS`), both -1 between calls.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

from .loop import StepFailure

SOURCE = Path(__file__).with_name("kernel.c")
#: function ids of kernel.c
FUNCTIONS = ("fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2DoStep", "fmi2GetReal",
             "fmi2GetInteger", "fmi2GetBoolean")
#: no fused multiply-add: a unit conversion rounds twice, as Python's ``x * f + o``
EXTRA_FLAGS = ("-ffp-contract=off",)
_R_REAL, _R_REAL_TF, _R_INT = 0, 1, 2


class Route(ctypes.Structure):
    _fields_ = [("kind", ctypes.c_int), ("pad", ctypes.c_int), ("dst", ctypes.c_void_p),
                ("src", ctypes.c_void_p), ("factor", ctypes.c_double),
                ("offset", ctypes.c_double)]


_P3 = ctypes.c_void_p * 3
_L3 = ctypes.c_longlong * 3


class Comp(ctypes.Structure):
    _fields_ = [("component", ctypes.c_void_p), ("set", _P3), ("get", _P3),
                ("do_step", ctypes.c_void_p), ("vr_out", _P3), ("vr_in", _P3),
                ("n_out", _L3), ("n_in", _L3), ("vals", _P3), ("chunk", _P3),
                ("before", ctypes.c_void_p), ("n_before", ctypes.c_longlong)]


class Failure(ctypes.Structure):
    _fields_ = [("k", ctypes.c_longlong), ("position", ctypes.c_int),
                ("function", ctypes.c_int), ("status", ctypes.c_int), ("pad", ctypes.c_int)]


WARN = ctypes.CFUNCTYPE(None, ctypes.c_longlong, ctypes.c_int, ctypes.c_int)

_LIB: list = []


def library_path() -> Path:
    """The compiled kernel for this machine, built first if needed."""
    from ..fmubuild.cached_library import cached_library

    return cached_library(SOURCE, "kernel", "vkernel", EXTRA_FLAGS)


def load():
    """The kernel library (loaded once per process)."""
    if not _LIB:
        lib = ctypes.CDLL(str(library_path()))
        lib.vk_run.restype = ctypes.c_longlong
        lib.vk_run.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p,
                               ctypes.c_longlong, ctypes.c_longlong, ctypes.c_longlong,
                               ctypes.c_double, ctypes.c_double, ctypes.c_void_p, WARN,
                               ctypes.POINTER(Failure), ctypes.POINTER(ctypes.c_double)]
        _LIB.append(lib)
    return _LIB[0]


def where() -> tuple[int, int]:
    """(component position, function id) of the FMI call the kernel is in, or (-1, -1)."""
    arr = (ctypes.c_int * 2).in_dll(load(), "vk_where")
    return arr[0], arr[1]


def _fptr(f) -> int:
    return ctypes.cast(f, ctypes.c_void_p).value


def _routes(routes, routes_tf) -> ctypes.Array:
    out = []
    for d, di, s, si in routes:
        size = ctypes.sizeof(d._type_)
        kind = _R_REAL if d._type_ is ctypes.c_double else _R_INT
        out.append(Route(kind, 0, ctypes.addressof(d) + di * size,
                         ctypes.addressof(s) + si * size, 1.0, 0.0))
    for d, di, s, si, f, o in routes_tf:
        size = ctypes.sizeof(d._type_)
        out.append(Route(_R_REAL_TF, 0, ctypes.addressof(d) + di * size,
                         ctypes.addressof(s) + si * size, f, o))
    return (Route * max(len(out), 1))(*out), len(out)


class CKernel:
    """The plan of ``comps`` (CompPlans with chunk arrays allocated) bound to the kernel.

    :meth:`run` has the contract of :func:`verifier.master.loop.run_steps`.
    """

    def __init__(self, comps, t0: float, h: float, on_warning, stop_flag=None,
                 profile: bool = False):
        from .plan import TYPES

        self._lib = load()
        self.comps = comps
        self.t0, self.h = t0, h
        self._keep = []
        arr = (Comp * len(comps))()
        for c, p in zip(arr, comps):
            inst = p.inst
            c.component = inst.component
            for j, t in enumerate(TYPES):
                b = p.buffers[t]
                c.set[j] = _fptr(getattr(inst, f"f_set{t}")) if b.n_in else None
                c.get[j] = _fptr(getattr(inst, f"f_get{t}")) if b.n_out else None
                c.vr_out[j] = ctypes.addressof(b.vr_out)
                c.vr_in[j] = ctypes.addressof(b.vr_in)
                c.n_out[j], c.n_in[j] = b.n_out, b.n_in
                c.vals[j] = ctypes.addressof(b.vals)
                c.chunk[j] = ctypes.addressof(p.chunk_store[t])
            c.do_step = _fptr(inst.f_doStep)
            before, n_before = _routes(p.before_routes, p.before_routes_tf)
            self._keep.append(before)
            c.before, c.n_before = ctypes.addressof(before), n_before
        self._comps = arr
        self._start, self._n_start = _routes([r for p in comps for r in p.start_routes],
                                             [r for p in comps for r in p.start_routes_tf])
        if stop_flag is not None:
            buf, idx = stop_flag
            self._stop = ctypes.addressof(buf) + idx * ctypes.sizeof(buf._type_)
        else:
            self._stop = None
        names = [p.name for p in comps]

        def warn(k, pos, function):
            name = FUNCTIONS[function]
            t = t0 + k * h
            on_warning(names[pos], name, t + h if name.startswith("fmi2Get") else t)

        self._warn = WARN(warn)   # kept alive as long as the kernel
        self._failure = Failure()
        self.fmu_time = ctypes.c_double(0.0) if profile else None

    def run(self, k_first: int, k_end: int) -> int:
        """Run macro steps ``k_first .. k_end-1`` writing rows ``k - k_first`` of the chunk
        arrays; returns the communication point reached. Raises :class:`StepFailure`."""
        reached = self._lib.vk_run(
            ctypes.addressof(self._comps), len(self.comps), ctypes.addressof(self._start),
            self._n_start, k_first, k_end, self.t0, self.h, self._stop, self._warn,
            ctypes.byref(self._failure),
            ctypes.byref(self.fmu_time) if self.fmu_time is not None else None)
        if reached < 0:
            f = self._failure
            raise StepFailure(f.k, f.position, self.comps[f.position].name,
                              FUNCTIONS[f.function], f.status)
        return reached
