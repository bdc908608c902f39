"""The project's reader of an FMI 2.0 ``modelDescription.xml``: what the master, the signal
catalogue and the SSP tools use of it, parsed with lxml (already the SSP reader's parser).

It replaces fmpy's ``read_model_description`` on the run path: importing fmpy costs about
60 ms of CPU (its dataclasses, attrs, NumPy's build configuration), a fifth of a whole
``verify simulate --no-log``, for a description the tool reads a few attributes of. FMPy
stays the independent reading in the tests (tests/test_fmu_description.py compares both on
every FMU the tests have).

Read: the root attributes (``fmiVersion``, ``guid``, ``modelName``, ``generationTool``), the
``CoSimulation`` capability flags, ``UnitDefinitions`` (base units with factor and offset),
``TypeDefinitions`` (a variable takes unit, display unit, min, max and nominal from its
``declaredType`` unless it gives its own, FMI 2.0 section 2.2.3), ``ModelVariables`` with
FMI 2.0's defaults (causality ``local``, variability ``continuous``, ``initial`` from table
2.2.7 as FMPy derives it) and ``ModelStructure`` (derivatives, initial unknowns and their
dependencies). Only FMI 2.0 is read: another ``fmiVersion`` (1.0, 3.0) is refused naming it.

What FMI 2.0 requires is refused when missing or malformed, naming the element, its line
and the attribute (the callers name the FMU file): ``fmiVersion``, ``guid``, the
``CoSimulation`` element's ``modelIdentifier``, a unique ``name`` per variable, and numbers
that parse as the standard's schema types them (``min``/``max``/``nominal``/``start`` of
Real as ``xs:double``, of Integer and Enumeration as ``xs:int``, a Boolean's ``start`` as
``xs:boolean``): a bound that does not parse is never dropped silently.

A description read from an FMU file is kept in memory by the file's SHA-256 (one cache for
the master and :func:`verifier.system.variables.read_variables`): every run of a sweep or
campaign extracts the same FMUs anew; the same bytes have the same description, and nothing
read is changed afterwards.
"""

from __future__ import annotations

import hashlib
import io
import math
import re
import threading
import zipfile
from pathlib import Path

from .variables import BASE_UNITS, UnitDefinition, VariableRecord

__all__ = ["CoSimulation", "DescriptionError", "ModelDescription", "Unknown", "describe",
           "hash_and_describe", "parse_description", "sha256"]

#: FMU file SHA-256 -> its ModelDescription (least recently read dropped beyond the bound)
_BY_HASH: dict[str, "ModelDescription"] = {}
_MAX_KEPT = 64
_LOCK = threading.Lock()

#: FMI 2.0 section 2.2.7 (as FMPy applies it): variability -> causality -> default initial
_INITIAL = {
    "constant": {"output": "exact", "local": "exact"},
    "fixed": {"parameter": "exact", "calculatedParameter": "calculated", "local": "calculated"},
    "tunable": {"parameter": "exact", "calculatedParameter": "calculated",
                "local": "calculated"},
    "discrete": {"input": "exact", "output": "calculated", "local": "calculated"},
    "continuous": {"input": "exact", "output": "calculated", "local": "calculated",
                   "independent": None},
}
_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")
#: the CoSimulation attributes read, with their FMI 2.0 defaults
_CS_FLAGS = ("needsExecutionTool", "canHandleVariableCommunicationStepSize",
             "canInterpolateInputs", "canRunAsynchronuously",
             "canBeInstantiatedOnlyOncePerProcess", "canNotUseMemoryManagementFunctions",
             "canGetAndSetFMUstate", "canSerializeFMUstate", "providesDirectionalDerivative")


#: XML Schema part 2 lexical forms (section 3.2.5 xs:double, with XSD 1.1's "+INF"; 3.3.17
#: xs:int; 3.2.2 xs:boolean), after the whiteSpace="collapse" both types have; digits are
#: ASCII's (a str pattern's \d, like int() and float(), also takes other scripts' digits)
_XS_DOUBLE = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?|[+-]?INF|NaN")
_XS_INT = re.compile(r"[+-]?[0-9]+")
_XS_BOOLEAN = ("true", "false", "1", "0")
_INT_RANGE = (-2**31, 2**31 - 1)
_UINT_RANGE = (0, 2**32 - 1)
#: what whiteSpace="collapse" removes at the ends (str.strip() also takes NBSP, NEL, ...)
_XML_BLANKS = " \t\n\r"
_XML_LIST = re.compile(r"[ \t\n\r]+")


class DescriptionError(Exception):
    """The model description cannot be read (no such member, malformed XML or attribute)."""


def _required(el, key: str) -> str:
    """The text of attribute ``key`` of element ``el``, which FMI 2.0 requires."""
    text = el.get(key)
    if text is None or not text.strip(_XML_BLANKS):
        raise DescriptionError(f"{_where(el)} has no {key} attribute, "
                               "which FMI 2.0 requires")
    return text


class CoSimulation:
    """The ``<CoSimulation>`` element: ``modelIdentifier``, ``maxOutputDerivativeOrder`` and
    the Boolean capability flags, under their FMI names."""

    def __init__(self, el):
        self.modelIdentifier: str = _required(el, "modelIdentifier")
        for name in _CS_FLAGS:
            setattr(self, name, _flag(el, name))
        self.maxOutputDerivativeOrder = _int(el, "maxOutputDerivativeOrder", 0, *_UINT_RANGE,
                                             "an unsigned integer (xs:unsignedInt)")


class Unknown:
    """One ``<Unknown>`` of the model structure: its ``variable`` record and the records of
    its ``dependencies`` (None when the attribute is missing: it depends on everything)."""

    __slots__ = ("variable", "dependencies")

    def __init__(self, variable: VariableRecord, dependencies: list | None):
        self.variable = variable
        self.dependencies = dependencies


class ModelDescription:
    """What is read of one ``modelDescription.xml`` (FMPy's attribute names, so code written
    against FMPy's description reads this one alike): ``variables`` is name ->
    :class:`VariableRecord` (declared types applied), ``units`` name ->
    :class:`UnitDefinition`, ``modelVariables`` the records in file order; ``platforms``
    the ``binaries/`` folders of the FMU file holding a library (empty for XML text)."""

    def __init__(self, fmi_version: str):
        self.fmiVersion = fmi_version
        self.guid = self.modelName = self.generationTool = self.description = None
        self.coSimulation: CoSimulation | None = None
        self.modelExchange = False
        self.units: dict[str, UnitDefinition] = {}
        self.variables: dict[str, VariableRecord] = {}
        self.modelVariables: list[VariableRecord] = []
        self.derivatives: list[Unknown] = []
        self.initialUnknowns: list[Unknown] = []
        self.outputs: list[Unknown] = []
        self.platforms: frozenset[str] = frozenset()


def sha256(path: str | Path) -> str:
    """Hex SHA-256 digest of the file at ``path``."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def describe(path: str | Path, digest: str | None = None) -> ModelDescription:
    """The description of the FMU file (or unpacked FMU folder) at ``path``; an FMU file is
    read once per content (``digest``: its SHA-256 when the caller has it). Raises
    :class:`DescriptionError`."""
    path = Path(path)
    if path.is_dir():
        return _read_folder(path)
    return _kept(digest or sha256(path), lambda: _read_zip(path))


def hash_and_describe(path: str | Path) -> tuple[str, ModelDescription]:
    """(SHA-256, description) of the FMU file at ``path``, its bytes read once (the master
    needs both). Raises :class:`DescriptionError` or OSError."""
    data = Path(path).read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    return digest, _kept(digest, lambda: _read_zip(io.BytesIO(data)))


def _kept(digest: str, read) -> ModelDescription:
    """The kept description of the FMU of SHA-256 ``digest``, else ``read()`` kept."""
    with _LOCK:
        known = _BY_HASH.get(digest)
    if known is not None:
        return known
    md = read()
    with _LOCK:
        _BY_HASH[digest] = md
        while len(_BY_HASH) > _MAX_KEPT:
            del _BY_HASH[next(iter(_BY_HASH))]
    return md


def _read_folder(path: Path) -> ModelDescription:
    try:
        data = (path / "modelDescription.xml").read_bytes()
    except OSError as exc:
        raise DescriptionError(f"no modelDescription.xml ({exc.strerror})") from None
    binaries = path / "binaries"
    names = [f"binaries/{d.name}/{f.name}" for d in binaries.iterdir() if d.is_dir()
             for f in d.iterdir()] if binaries.is_dir() else []
    return parse_description(data, names)


def _read_zip(path) -> ModelDescription:
    try:
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
            try:
                data = z.read("modelDescription.xml")
            except KeyError:
                raise DescriptionError("there is no item named 'modelDescription.xml' in "
                                       "the archive") from None
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise DescriptionError(f"not an FMU (zip) file: {exc}") from None
    return parse_description(data, names)


def parse_description(data: bytes, names=()) -> ModelDescription:
    """The :class:`ModelDescription` of ``modelDescription.xml`` text ``data``; ``names``:
    the FMU's member names (for :attr:`ModelDescription.platforms`). Raises
    :class:`DescriptionError`."""
    from lxml import etree

    try:
        root = etree.fromstring(bytes(data), parser=etree.XMLParser(
            resolve_entities=False, no_network=True, remove_comments=True))
    except etree.XMLSyntaxError as exc:
        raise DescriptionError(f"malformed XML: {exc}") from None
    if root.tag != "fmiModelDescription":
        raise DescriptionError(f"the root element is <{root.tag}>, not <fmiModelDescription>")
    md = ModelDescription(_required(root, "fmiVersion"))
    if md.fmiVersion != "2.0":
        # FMI 1.0 and 3.0 name and place things otherwise: reading them as 2.0 would give
        # an empty description and confusing errors later
        raise DescriptionError(f"<{root.tag}> (line {root.sourceline}): fmiVersion="
                               f"'{md.fmiVersion}': the FMU is FMI {md.fmiVersion}; only "
                               "FMI 2.0 is supported")
    md.guid = _required(root, "guid")
    for key in ("modelName", "generationTool", "description"):
        setattr(md, key, root.get(key))
    cs = root.find("CoSimulation")
    md.coSimulation = CoSimulation(cs) if cs is not None else None
    md.modelExchange = root.find("ModelExchange") is not None
    md.platforms = frozenset(n.split("/")[1] for n in names
                             if n.startswith("binaries/") and n.count("/") == 2
                             and not n.endswith("/"))
    md.units = _units(root)
    types = {t.get("name"): t[0] for t in root.iterfind("TypeDefinitions/SimpleType")
             if len(t)}
    mv = root.find("ModelVariables")
    lines: dict[str, int] = {}
    for sv in (mv if mv is not None else ()):
        if sv.tag != "ScalarVariable":
            continue
        name = _required(sv, "name")
        if name in lines:   # FMI 2.0 section 2.2.7: a name is unique among the variables
            raise DescriptionError(f"variable '{name}' (line {sv.sourceline}): the name "
                                   f"is already that of the variable of line {lines[name]}")
        lines[name] = sv.sourceline
        rec = _record(sv, types, md.units)
        md.modelVariables.append(rec)
        md.variables[rec.name] = rec
    for attr, path in (("outputs", "Outputs"), ("derivatives", "Derivatives"),
                       ("initialUnknowns", "InitialUnknowns")):
        setattr(md, attr, [_unknown(u, md.modelVariables)
                           for u in root.iterfind(f"ModelStructure/{path}/Unknown")])
    return md


def _units(root) -> dict[str, UnitDefinition]:
    out = {}
    for u in root.iterfind("UnitDefinitions/Unit"):
        b = u.find("BaseUnit")
        name = u.get("name")
        factor = _float(b, "factor", 1.0) if b is not None else 1.0
        offset = _float(b, "offset", 0.0) if b is not None else 0.0
        if factor == 0 or not math.isfinite(factor) or not math.isfinite(offset):
            # schema-valid (INF, NaN, 0) but no unit: the master divides by the factor
            raise DescriptionError(f"{_where(b)}: factor="
                                   f"{b.get('factor')!r}, offset={b.get('offset')!r} is no "
                                   "conversion (a finite, non-zero factor and a finite offset)")
        out[name] = UnitDefinition(
            name, tuple(_int(b, k, 0) for k in BASE_UNITS) if b is not None else None,
            factor, offset)
    return out


def _record(sv, types: dict, units: dict) -> VariableRecord:
    """The record of ``<ScalarVariable>`` ``sv``: its own attributes first, then those of
    its declared type (``types``: name -> its type element)."""
    a = sv.attrib
    name = a.get("name")
    value = next((c for c in sv if c.tag in _TYPES), None)
    if value is None:
        raise DescriptionError(f"variable '{name}' (line {sv.sourceline}) has no type element")
    own = value.attrib
    declared = own.get("declaredType")
    dt = types.get(declared, None) if declared is not None else None
    if declared is not None and dt is None:
        raise DescriptionError(f"variable '{name}' (line {sv.sourceline}) has declaredType="
                               f"'{declared}', which is not defined")
    t = value.tag
    causality = a.get("causality", "local")
    variability = a.get("variability") or "continuous"
    initial = a.get("initial")
    if initial is None:
        try:
            initial = _INITIAL[variability][causality]
        except KeyError:
            raise DescriptionError(
                f"variable '{name}' (line {sv.sourceline}) has an illegal combination of "
                f"causality='{causality}' and variability='{variability}'") from None
    _required(sv, "valueReference")   # present: the default below is never taken
    vr = _int(sv, "valueReference", 0, *_UINT_RANGE, "an unsigned integer (xs:unsignedInt)")
    real = t == "Real"

    def attr(key: str, of_variable: bool = True):
        """(text, element) of ``key``: the variable's own (an empty one counts as not
        given), else its declared type's; (None, None) when neither gives it."""
        if of_variable and own.get(key):
            return own.get(key), sv
        if dt is not None and dt.get(key) not in (None, ""):
            return dt.get(key), dt
        return None, None

    def number(key: str, of_variable: bool = True) -> float | None:
        text, where = attr(key, of_variable)
        return None if text is None else _number(text, t, key, name, where)

    bounded = t in ("Real", "Integer", "Enumeration")
    lo, hi = number("min", bounded), number("max", bounded)
    unit = attr("unit")[0] if real else None
    start = own.get("start")
    if start is not None:
        _check_start(start, t, name, sv)
    rq = attr("relativeQuantity")[0] if real else None
    relative = rq is not None and _boolean(rq, "relativeQuantity", sv)
    return VariableRecord(
        name, vr, t, causality, variability, initial, unit,
        attr("displayUnit")[0] if real else None, lo, hi,
        number("nominal") if real else None,
        start, a.get("description"), declared,
        units.get(unit) if unit else None,
        relative)


def _unknown(u, variables: list) -> Unknown:
    def var(index: str | None):
        # xs:unsignedInt, 1-based
        s = (index or "").strip(_XML_BLANKS)
        if not _is_int(s, (1, len(variables))):
            raise DescriptionError(f"<Unknown> (line {u.sourceline}): no variable of index "
                                   f"{index!r}")
        return variables[int(s) - 1]

    deps = u.get("dependencies")
    return Unknown(var(u.get("index")),
                   None if deps is None else [var(d) for d in _XML_LIST.split(deps) if d])


def _number(text: str, kind: str, key: str, name, el) -> float:
    """Attribute ``key`` = ``text`` of variable ``name`` (given on element ``el``) as a
    float, refused unless it is of the schema type FMI 2.0 gives it for a ``kind``
    variable: ``xs:double`` for Real, ``xs:int`` for Integer and Enumeration."""
    s = text.strip(_XML_BLANKS)
    ok = _XS_DOUBLE.fullmatch(s) if kind == "Real" else _is_int(s, _INT_RANGE)
    if not ok:
        what = "a number (xs:double)" if kind == "Real" else "a 32-bit integer (xs:int)"
        where = f"line {el.sourceline}" if el.tag == "ScalarVariable" else \
            f"its declared type's <{el.tag}>, line {el.sourceline}"
        raise DescriptionError(f"variable '{name}' ({where}): {key}={text!r} is not {what}")
    return float(s)


def _check_start(text: str, kind: str, name: str, sv) -> None:
    """Refuses a ``start`` value that is not of its variable's schema type."""
    if kind == "Boolean":
        _boolean(text, "start", sv)
    elif kind != "String":
        _number(text, kind, "start", name, sv)


def _int(el, key: str, default: int, low: int = _INT_RANGE[0], high: int = _INT_RANGE[1],
         what: str = "an integer (xs:int)") -> int:
    """Attribute ``key`` of ``el`` as an integer in ``low``..``high`` (``xs:int`` by default;
    ``default`` when absent)."""
    return int(_schema_number(el, key, _XS_INT, what, default, (low, high)))


def _float(el, key: str, default: float) -> float:
    """Attribute ``key`` of ``el`` as an ``xs:double`` (``default`` when absent)."""
    return float(_schema_number(el, key, _XS_DOUBLE, "a number (xs:double)", default))


def _where(el) -> str:
    """Where element ``el`` is, for an error: its line, and the name of the variable or
    unit it belongs to when it has one (a line alone is hard to find in a generated
    description of thousands of variables)."""
    if el.tag == "ScalarVariable" and el.get("name") is not None:
        return f"variable '{el.get('name')}' (line {el.sourceline})"
    parent = el.getparent()
    if el.tag == "BaseUnit" and parent is not None and parent.get("name") is not None:
        return f"<BaseUnit> (line {el.sourceline}) of unit '{parent.get('name')}'"
    return f"<{el.tag}> (line {el.sourceline})"


def _schema_number(el, key: str, pattern, what: str, default, bounds=None):
    """The text of ``el``'s attribute ``key`` when it matches the schema type's ``pattern``
    (ASCII digits only: int() and float() also take other scripts' digits and ``1_0``),
    ``default`` when it is absent, else a located error (an empty value is no number)."""
    text = el.get(key)
    if text is None:
        return default
    s = text.strip(_XML_BLANKS)
    if not pattern.fullmatch(s) or (bounds and not _is_int(s, bounds)):
        raise DescriptionError(f"{_where(el)}: {key}={text!r} is not {what}")
    return s


def _is_int(s: str, bounds: tuple[int, int]) -> bool:
    """Whether ``s`` is an integer's lexical form (ASCII digits, optional sign) within
    ``bounds``; its digits are counted before int() reads them, which refuses more than
    4300 (a ValueError, not a number out of range)."""
    if not _XS_INT.fullmatch(s) or len(s.lstrip("+-").lstrip("0")) > 20:
        return False
    return bounds[0] <= int(s) <= bounds[1]


def _flag(el, key: str) -> bool:
    """Boolean attribute ``key`` of ``el`` (xs:boolean; false when absent)."""
    text = el.get(key)
    return False if text is None else _boolean(text, key, el)


def _boolean(text: str, key: str, el) -> bool:
    """``text``, attribute ``key`` of (or for) element ``el``, as an ``xs:boolean``."""
    s = text.strip(_XML_BLANKS)
    if s not in _XS_BOOLEAN:
        raise DescriptionError(f"{_where(el)}: {key}={text!r} is not a boolean (true, false, "
                               "1 or 0)")
    return s in ("true", "1")
