"""Python description of one FMU's interface: the single source of truth.

Both ``modelDescription.xml`` (:mod:`verifier.fmubuild.model_description`) and the C header with
the variable struct and value-reference table (:mod:`verifier.fmubuild.header`) are generated from
a :class:`ModelSpec`, so names, types, value references and start values cannot drift apart.

Value references are the 0-based position of the variable in ``ModelSpec.variables`` (unique
over all types); the 1-based ``index`` used by ``ModelStructure`` is that position + 1.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import uuid
from dataclasses import asdict, dataclass

TYPES = ("Real", "Integer", "Boolean")
CAUSALITIES = ("parameter", "input", "output", "local")
VARIABILITIES = ("fixed", "tunable", "discrete", "continuous")

_C_KEYWORDS = {
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else",
    "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long", "register",
    "restrict", "return", "short", "signed", "sizeof", "static", "struct", "switch", "typedef",
    "union", "unsigned", "void", "volatile", "while",
}
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Variable:
    """One FMI ScalarVariable.

    ``depends`` lists the names of the variables this output (or derivative) depends on during
    step mode (``ModelStructure/Outputs``/``Derivatives``); ``initial_depends`` the knowns it
    depends on in initialization mode (``InitialUnknowns``). ``None`` means "not an unknown".
    """

    name: str
    type: str                    #: Real | Integer | Boolean
    causality: str               #: parameter | input | output | local
    variability: str             #: fixed | tunable | discrete | continuous
    description: str
    start: float | int | bool | None = None
    unit: str | None = None      #: Real only; must be defined in verifier.fmubuild.fmi_units
    initial: str | None = None   #: exact | calculated (None: FMI default for the combination)
    depends: tuple[str, ...] | None = None
    initial_depends: tuple[str, ...] | None = None
    derivative_of: str | None = None  #: name of the state this Real is the derivative of
    #: range of the values the FMU accepts (fmi2SetReal/fmi2SetInteger refuse others, see
    #: :meth:`declared_min`); ``min_exclusive``/``max_exclusive`` make a bound strict.
    min: float | None = None
    max: float | None = None
    min_exclusive: bool = False
    max_exclusive: bool = False
    #: member of the generated C struct holding the value, e.g. ``M[0][2]``; default ``name``.
    #: Lets scalar FMI variables such as ``M_1_3`` form one C matrix for the equations.
    c_field: str | None = None

    @property
    def field(self) -> str:
        return self.c_field or self.name

    @property
    def declared_min(self) -> float | int | None:
        """The ``min`` attribute of modelDescription.xml: the smallest accepted value.

        FMI 2.0 bounds are inclusive, so a strict bound is written as the next representable
        value (``x > 0`` is exactly ``x >= 5e-324`` for a double, ``n > 0`` is ``n >= 1``):
        the XML then says exactly what the glue enforces."""
        return _inclusive(self.type, self.min, self.min_exclusive, math.inf)

    @property
    def declared_max(self) -> float | int | None:
        """The ``max`` attribute of modelDescription.xml (see :attr:`declared_min`)."""
        return _inclusive(self.type, self.max, self.max_exclusive, -math.inf)

    def accepts(self, value) -> bool:
        """Whether ``value`` is inside the bounds (what the glue checks)."""
        lo, hi = self.declared_min, self.declared_max
        return (lo is None or value >= lo) and (hi is None or value <= hi)

    @property
    def c_type(self) -> str:
        return {"Real": "fmi2Real", "Integer": "fmi2Integer", "Boolean": "fmi2Boolean"}[self.type]


@dataclass(frozen=True)
class InternalField:
    """Model memory that is not an FMI variable (states, RNG, sample counters).

    It lives in the generated ``ModelInternal`` struct, so it is part of the FMU state copied by
    ``fmi2GetFMUstate`` and serialised by ``fmi2SerializeFMUstate``.
    """

    name: str
    c_type: str         #: double | int32_t | uint64_t | int
    count: int = 1
    description: str = ""


@dataclass(frozen=True)
class ModelSpec:
    model_identifier: str      #: C identifier; names the binary and the .fmu
    model_name: str
    description: str
    variables: tuple[Variable, ...]
    internal: tuple[InternalField, ...] = ()
    sources: tuple[str, ...] = ("model.c",)   #: model sources next to spec.py
    log_categories: tuple[tuple[str, str], ...] = (
        ("logStatusError", "Errors: wrong call sequence, bad arguments, bad parameters"),
        ("logStatusWarning", "Warnings"),
        ("logStatusDiscard", "Requests that were discarded"),
        ("logCalls", "Every FMI function call with its arguments"),
    )
    version: str = "1.0"
    default_step: float = 1e-3
    default_stop_time: float = 2.0

    # -- lookups ---------------------------------------------------------------------------
    def index_of(self, name: str) -> int:
        """1-based ModelVariables index of ``name``."""
        for i, v in enumerate(self.variables):
            if v.name == name:
                return i + 1
        raise KeyError(f"{self.model_identifier}: no variable named {name!r}")

    def variable(self, name: str) -> Variable:
        """The variable called ``name``."""
        return self.variables[self.index_of(name) - 1]

    def value_reference(self, name: str) -> int:
        """The FMI value reference of the variable called ``name`` (its index from 0)."""
        return self.index_of(name) - 1

    @property
    def states(self) -> list[Variable]:
        """Continuous states: the variables some derivative refers to, in derivative order."""
        return [self.variable(v.derivative_of) for v in self.variables if v.derivative_of]

    # -- checks ----------------------------------------------------------------------------
    def check(self) -> None:
        """Raise ValueError on an inconsistent spec (a programming error, not user input)."""
        from .fmi_units import UNITS

        if not _IDENT.match(self.model_identifier):
            raise ValueError(f"model identifier {self.model_identifier!r} is not a C identifier")
        seen: set[str] = set()
        names = {w.name for w in self.variables}
        for v in self.variables:
            where = f"{self.model_identifier}.{v.name}"
            if not _IDENT.match(v.name) or v.name in _C_KEYWORDS:
                raise ValueError(f"{where}: name must be a C identifier and not a C keyword")
            if v.name in seen:
                raise ValueError(f"{where}: duplicate name")
            seen.add(v.name)
            if v.type not in TYPES or v.causality not in CAUSALITIES \
                    or v.variability not in VARIABILITIES:
                raise ValueError(f"{where}: bad type/causality/variability")
            if v.type == "Real":
                if v.unit is None:
                    raise ValueError(f"{where}: every Real needs a unit")
                if v.unit not in UNITS:
                    raise ValueError(f"{where}: unit {v.unit!r} is not in fmi_units.UNITS")
            elif v.unit is not None:
                raise ValueError(f"{where}: only Reals carry units in FMI 2.0")
            if v.type != "Real" and v.variability == "continuous":
                raise ValueError(f"{where}: only Reals can be continuous")
            needs_start = v.causality in ("parameter", "input") or v.initial == "exact"
            if needs_start and v.start is None:
                raise ValueError(f"{where}: needs a start value")
            if v.initial == "calculated" and v.start is not None:
                raise ValueError(f"{where}: calculated variables have no start value")
            if isinstance(v.start, float) and not math.isfinite(v.start):
                raise ValueError(f"{where}: start value must be finite")
            if v.min is not None or v.max is not None or v.min_exclusive or v.max_exclusive:
                if v.type not in ("Real", "Integer"):
                    raise ValueError(f"{where}: only Reals and Integers carry min/max")
                if (v.min_exclusive and v.min is None) or (v.max_exclusive and v.max is None):
                    raise ValueError(f"{where}: an exclusive bound needs its value")
                for b in (v.min, v.max):
                    if b is not None and not math.isfinite(b):
                        raise ValueError(f"{where}: bounds must be finite")
                lo, hi = v.declared_min, v.declared_max
                if lo is not None and hi is not None and lo > hi:
                    raise ValueError(f"{where}: min is above max")
                if v.start is not None and not v.accepts(v.start):
                    raise ValueError(f"{where}: start value {v.start!r} is outside its bounds")
            for dep in (v.depends or ()) + (v.initial_depends or ()):
                if dep not in names:
                    raise ValueError(f"{where}: unknown dependency {dep!r}")
            if v.causality == "output" and v.depends is None:
                raise ValueError(f"{where}: outputs must declare their dependencies")
            if v.derivative_of:
                state = self.variable(v.derivative_of)
                if state.type != "Real" or v.type != "Real":
                    raise ValueError(f"{where}: states and derivatives are Real")
        for f in self.internal:
            if not _IDENT.match(f.name) or f.count < 1:
                raise ValueError(f"{self.model_identifier}: bad internal field {f.name!r}")

    # -- identity --------------------------------------------------------------------------
    def canonical_json(self) -> str:
        """Deterministic text of the whole spec (sorted keys, repr floats)."""
        return json.dumps(asdict(self), sort_keys=True, separators=(",", ":"), default=repr)

    def guid(self, *extra_texts: str) -> str:
        """GUID derived from the spec and the model sources: same inputs, same GUID."""
        h = hashlib.sha256(self.canonical_json().encode("utf-8"))
        for text in extra_texts:
            h.update(b"\0")
            h.update(text.encode("utf-8"))
        return "{" + str(uuid.UUID(bytes=h.digest()[:16], version=5)) + "}"


# -- helpers that keep the per-model specs short ---------------------------------------------
def param(name: str, start, unit: str | None, description: str, *, type: str | None = None,
          variability: str = "fixed", min=None, max=None, gt=None, lt=None,
          c_field: str | None = None) -> Variable:
    """A parameter (causality parameter, initial exact).

    ``min``/``max`` are inclusive bounds, ``gt``/``lt`` strict ones (value > gt, < lt);
    the glue refuses a value outside them at fmi2SetReal/fmi2SetInteger."""
    if gt is not None and min is not None or lt is not None and max is not None:
        raise ValueError(f"{name}: give min or gt, max or lt, not both")
    vtype = type or _infer_type(start)
    if vtype == "Real":
        start = float(start)
    elif vtype == "Integer":
        start = int(start)
    else:
        start = bool(start)
    return Variable(name, vtype, "parameter", variability, description, start=start,
                    unit=unit if vtype == "Real" else None, initial="exact",
                    min=gt if gt is not None else min, max=lt if lt is not None else max,
                    min_exclusive=gt is not None, max_exclusive=lt is not None,
                    c_field=c_field)



#: Unit and bounds of each vehicle-file quantity that FMUs declare as a parameter, in one
#: place, so every FMU declares it alike; the start value is the vehicle's attribute of the
#: same name, the description is each model's own (what the quantity means there).
#: (gear_ratio is not here: the Controller declares it > 0, Plant and PlantHiFi unbounded.)
VEHICLE_QUANTITIES = {
    "m_b": ("kg", {"gt": 0.0}),
    "I_b": ("kg.m2", {"min": 0.0}),
    "l": ("m", {"gt": 0.0}),
    "r_w": ("m", {"gt": 0.0}),
    "m_w": ("kg", {"min": 0.0}),
    "I_w": ("kg.m2", {"min": 0.0}),
    "b_w": ("N.m.s/rad", {"min": 0.0}),
    "g": ("m/s2", {}),
    "tau_m": ("s", {"min": 0.0}),
    "torque_max": ("N.m", {"min": 0.0}),
    "imu_distance": ("m", {}),
    "ground_angle": ("rad", {"gt": 0.0}),
    "encoder_resolution": ("rad", {"gt": 0.0}),
    "gyro_sensitivity": ("s/rad", {"gt": 0.0}),
    "accel_sensitivity": ("s2/m", {"gt": 0.0}),
}


def vehicle_param(vehicle, name: str, description: str) -> Variable:
    """The parameter ``name`` of :data:`VEHICLE_QUANTITIES`, started at ``vehicle.<name>``."""
    unit, bounds = VEHICLE_QUANTITIES[name]
    return param(name, getattr(vehicle, name), unit, description, **bounds)

def real_input(name: str, start: float, unit: str, description: str) -> Variable:
    """A continuous Real input started at ``start`` in ``unit`` (an FMI unit name; SI)."""
    return Variable(name, "Real", "input", "continuous", description, start=float(start), unit=unit)


def int_input(name: str, start: int, description: str) -> Variable:
    """A discrete Integer input started at ``start`` (no unit)."""
    return Variable(name, "Integer", "input", "discrete", description, start=int(start))


def output(name: str, unit: str | None, description: str, *, type: str = "Real",
           variability: str | None = None, depends: tuple[str, ...] = (),
           initial_depends: tuple[str, ...] = (), c_field: str | None = None) -> Variable:
    """An output computed by the model (initial calculated)."""
    var = variability or ("continuous" if type == "Real" else "discrete")
    return Variable(name, type, "output", var, description, unit=unit if type == "Real" else None,
                    initial="calculated", depends=tuple(depends),
                    initial_depends=tuple(initial_depends), c_field=c_field)


def local(name: str, unit: str, description: str, *, derivative_of: str | None = None,
          depends: tuple[str, ...] | None = None,
          initial_depends: tuple[str, ...] = ()) -> Variable:
    """A calculated local Real (a state or a state derivative)."""
    return Variable(name, "Real", "local", "continuous", description, unit=unit,
                    initial="calculated", derivative_of=derivative_of, depends=depends,
                    initial_depends=tuple(initial_depends))


def _inclusive(vtype: str, bound, exclusive: bool, toward: float):
    if bound is None:
        return None
    if vtype == "Integer":
        b = int(bound)
        return b + (1 if toward > 0 else -1) if exclusive else b
    b = float(bound)
    return math.nextafter(b, toward) if exclusive else b


def _infer_type(start) -> str:
    if isinstance(start, bool):
        return "Boolean"
    if isinstance(start, int):
        return "Integer"
    return "Real"
