"""The step plan: everything the hot loop touches, prepared once before the run.

Per component: ctypes value-reference arrays and one value buffer per type laid out
``[outputs..., connected inputs...]`` (``fmi2GetX`` writes the output part, ``fmi2SetX`` reads
the input part, the log and the result recorder read the whole buffer). Connections become
routes ``(destination buffer, index, source buffer, index[, factor, offset])`` split into
those applied at the start of the macro step (Jacobi, and cut edges of the derived
Gauss-Seidel order) and those applied just before their destination steps.

The plan is plain data (buffers, indices, C function pointers): the compiled kernel
(:mod:`verifier.master.kernel`) and the Python reference loop (:mod:`verifier.master.loop`)
run the same plan.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field

from ..errors import InputError
from ..names import did_you_mean
from .fmu import FMUInstance
from .status import RunStatus

_CT = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}
# NumPy dtypes by name: with the compiled kernel, a run whose observers do not read its
# points through NumPy never imports it (some 50 ms of a 0.3 s ``verify simulate``), so the
# chunk storage below is ctypes (the Python reference loop copies rows through NumPy views)
_NP = {"Real": "float64", "Integer": "int64", "Boolean": "bool"}
_NP_SIZE = {"Real": 8, "Integer": 8, "Boolean": 1}
_CHUNK_NP = {"Real": "float64", "Integer": "int32", "Boolean": "int32"}
TYPES = ("Real", "Integer", "Boolean")


@dataclass
class TypedBuffer:
    """Outputs and connected inputs of one type of one component."""

    type: str
    outputs: list            #: fmpy ModelVariables
    inputs: list
    vals: object = None      #: ctypes array [outputs..., inputs...]
    out: object = None       #: view on the output part
    inp: object = None       #: view on the input part
    vr_out: object = None
    vr_in: object = None

    def __post_init__(self):
        ct = _CT[self.type]
        n_o, n_i = len(self.outputs), len(self.inputs)
        self.vals = (ct * (n_o + n_i))()
        size = ctypes.sizeof(ct)
        self.out = (ct * n_o).from_buffer(self.vals, 0)
        self.inp = (ct * n_i).from_buffer(self.vals, n_o * size)
        self.vr_out = (ctypes.c_uint * n_o)(*[v.valueReference for v in self.outputs])
        self.vr_in = (ctypes.c_uint * n_i)(*[v.valueReference for v in self.inputs])

    @property
    def n_out(self) -> int:
        return len(self.outputs)

    @property
    def n_in(self) -> int:
        return len(self.inputs)

    def index_out(self, name: str) -> int:
        """Position of the output ``name`` in :attr:`outputs`."""
        return [v.name for v in self.outputs].index(name)

    def index_in(self, name: str) -> int:
        """Position of the input ``name`` in :attr:`inputs`."""
        return [v.name for v in self.inputs].index(name)


@dataclass
class CompPlan:
    """One component in the plan."""

    name: str
    inst: FMUInstance
    buffers: dict[str, TypedBuffer]
    start_routes: list = field(default_factory=list)   #: applied at the start of the step
    before_routes: list = field(default_factory=list)  #: applied just before this one steps
    start_routes_tf: list = field(default_factory=list)
    before_routes_tf: list = field(default_factory=list)
    #: ctypes storage of the chunk rows per type, see allocate_chunk
    chunk_store: dict[str, ctypes.Array] = field(default_factory=dict)
    _rows: int = field(default=0, init=False, repr=False)
    _chunk: dict | None = field(default=None, init=False, repr=False)
    _views: dict | None = field(default=None, init=False, repr=False)

    @property
    def real(self) -> TypedBuffer:
        return self.buffers["Real"]

    @property
    def integer(self) -> TypedBuffer:
        return self.buffers["Integer"]

    @property
    def boolean(self) -> TypedBuffer:
        return self.buffers["Boolean"]

    def fields(self):
        """(variable, causality) in log/record order: Reals, Integers, Booleans; outputs
        before inputs within each type."""
        for t in TYPES:
            b = self.buffers[t]
            for v in b.outputs:
                yield v, "output"
            for v in b.inputs:
                yield v, "input"

    def row_bytes(self) -> int:
        """Bytes of one recorded communication point of this component."""
        return sum((b.n_out + b.n_in) * _NP_SIZE[t] for t, b in self.buffers.items())

    def allocate_chunk(self, n_rows: int) -> None:
        """Chunk storage: ``n_rows`` communication points of ``[outputs..., inputs...]`` per
        type, as the buffers hold them (float64, and int32 for Integers and Booleans). The
        loop writes it; the observers read it after each chunk through :attr:`chunk`."""
        self._rows = n_rows
        self.chunk_store = {t: (_CT[t] * (n_rows * (self.buffers[t].n_out
                                                    + self.buffers[t].n_in)))()
                            for t in TYPES}
        self._chunk = self._views = None

    @property
    def chunk(self) -> dict:
        """The chunk storage as NumPy arrays ``(rows, outputs + inputs)`` per type (views, no
        copy), made at first use: only an observer of the points imports NumPy."""
        if self._chunk is None:
            import numpy as np

            self._chunk = {t: np.frombuffer(store, dtype=_CHUNK_NP[t]).reshape(
                self._rows, self.buffers[t].n_out + self.buffers[t].n_in)
                for t, store in self.chunk_store.items()}
        return self._chunk

    def _value_views(self) -> dict:
        # NumPy views of the value buffers, for the Python loop's row copies
        if self._views is None:
            import numpy as np

            self._views = {t: np.ctypeslib.as_array(self.buffers[t].vals)
                           if self.chunk[t].shape[1] else None for t in TYPES}
        return self._views

    def route_start(self) -> None:
        """Apply the start routes: the inputs that take their sources' outputs at t_k.
        (The "before" route inputs already hold the values belonging to t_k, see
        :mod:`verifier.master.loop`.)"""
        for d, di, s, si in self.start_routes:
            d[di] = s[si]
        for d, di, s, si, f, o in self.start_routes_tf:
            d[di] = s[si] * f + o

    def route_before(self) -> None:
        """Apply the "before" routes to the buffers (initialization only)."""
        for d, di, s, si in self.before_routes:
            d[di] = s[si]
        for d, di, s, si, f, o in self.before_routes_tf:
            d[di] = s[si] * f + o

    def capture(self, row: int) -> None:
        """Copy the values held now into chunk row ``row``."""
        if not 0 <= row < self._rows:
            raise IndexError(f"chunk row {row} of {self._rows}")
        for t in TYPES:
            vals = self.buffers[t].vals
            size = ctypes.sizeof(vals)
            if size:
                ctypes.memmove(ctypes.addressof(self.chunk_store[t]) + row * size,
                               vals, size)

    def capturer(self, k_first: int):
        """A fast equivalent of ``capture(k - k_first)`` for the loop: ``f(k)``."""
        pairs = [(self.chunk[t], view) for t, view in self._value_views().items()
                 if view is not None]

        def capture(k):
            row = k - k_first
            for chunk, view in pairs:
                chunk[row] = view
        return capture


def make_plan(order, insts, connections, scheme, cut):
    """CompPlans in ``order`` with buffers and routes (``scheme``: the
    :class:`verifier.master.schemes.Scheme`, which says which routes start the step)."""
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
        at_start = scheme.at_start(later, cut is not None and
                                   (c.start_element, c.end_element) in cut)
        if f == 1.0 and o == 0.0:
            route = (db.inp, db.index_in(dv.name), sb.out, sb.index_out(sv.name))
            (dst.start_routes if at_start else dst.before_routes).append(route)
        else:
            route = (db.inp, db.index_in(dv.name), sb.out, sb.index_out(sv.name), f, o)
            (dst.start_routes_tf if at_start else dst.before_routes_tf).append(route)
    return [plans[n] for n in order]


def init_graph(plans, insts, connections):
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


def stop_flag(plans, stop_outputs: dict[str, tuple[str, str]]):
    """(buffer, index, component, variable, status, reason) of the declared stop output, a
    Boolean output ``component.variable`` (``stop_outputs``: name -> (status, reason)), or
    None when none is declared."""
    if not stop_outputs:
        return None
    if len(stop_outputs) > 1:
        raise InputError(f"one stop output at most, got {', '.join(stop_outputs)}",
                         field="stop_when")
    (key, (status, reason)), = stop_outputs.items()
    if status not in _CLEAN_STOPS:
        raise InputError(f"stop output {key}: status {status!r} is not a clean end "
                         f"({', '.join(_CLEAN_STOPS)})", field="stop_when")
    comp, _, var = key.partition(".")
    by_name = {p.name: p for p in plans}
    if comp not in by_name:
        raise InputError(f"stop output {key}: unknown component '{comp}'"
                         f"{did_you_mean(comp, by_name)}", field="stop_when")
    b = by_name[comp].boolean
    names = [v.name for v in b.outputs]
    if var not in names:
        raise InputError(f"stop output {key}: {comp} has no Boolean output '{var}'"
                         f"{did_you_mean(var, names)}", field="stop_when")
    return b.out, names.index(var), comp, var, RunStatus(status), reason


#: run statuses a stop output may end a run with
_CLEAN_STOPS = tuple(s.value for s in RunStatus if s.clean and s != RunStatus.OK)
