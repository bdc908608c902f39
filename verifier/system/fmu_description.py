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
dependencies). Only FMI 2.0 is read in full; another version gives a description with just
its ``fmiVersion`` (the master refuses it naming the version).

A description read from an FMU file is kept in memory by the file's SHA-256 (one cache for
the master and :func:`verifier.system.variables.read_variables`): every run of a sweep or
campaign extracts the same FMUs anew; the same bytes have the same description, and nothing
read is changed afterwards.
"""

from __future__ import annotations

import hashlib
import io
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
_NO_TYPE: dict = {}   #: the type attributes of a variable without declaredType
#: the CoSimulation attributes read, with their FMI 2.0 defaults
_CS_FLAGS = ("needsExecutionTool", "canHandleVariableCommunicationStepSize",
             "canInterpolateInputs", "canRunAsynchronuously",
             "canBeInstantiatedOnlyOncePerProcess", "canNotUseMemoryManagementFunctions",
             "canGetAndSetFMUstate", "canSerializeFMUstate", "providesDirectionalDerivative")


class DescriptionError(Exception):
    """The model description cannot be read (no such member, malformed XML or attribute)."""


class CoSimulation:
    """The ``<CoSimulation>`` element: ``modelIdentifier``, ``maxOutputDerivativeOrder`` and
    the Boolean capability flags, under their FMI names."""

    def __init__(self, el):
        self.modelIdentifier: str = el.get("modelIdentifier") or ""
        for name in _CS_FLAGS:
            setattr(self, name, el.get(name) in ("true", "1"))
        self.maxOutputDerivativeOrder = _int(el, "maxOutputDerivativeOrder", 0)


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
    md = ModelDescription(root.get("fmiVersion") or "")
    if md.fmiVersion != "2.0":
        return md
    for key in ("guid", "modelName", "generationTool", "description"):
        setattr(md, key, root.get(key))
    cs = root.find("CoSimulation")
    md.coSimulation = CoSimulation(cs) if cs is not None else None
    md.modelExchange = root.find("ModelExchange") is not None
    md.platforms = frozenset(n.split("/")[1] for n in names
                             if n.startswith("binaries/") and n.count("/") == 2
                             and not n.endswith("/"))
    md.units = _units(root)
    types = {t.get("name"): dict(t[0].attrib)
             for t in root.iterfind("TypeDefinitions/SimpleType") if len(t)}
    mv = root.find("ModelVariables")
    for sv in (mv if mv is not None else ()):
        if sv.tag != "ScalarVariable" or sv.get("name") is None:
            continue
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
        out[name] = UnitDefinition(
            name, tuple(_int(b, k, 0) for k in BASE_UNITS) if b is not None else None,
            _float(b, "factor", 1.0) if b is not None else 1.0,
            _float(b, "offset", 0.0) if b is not None else 0.0)
    return out


def _record(sv, types: dict, units: dict) -> VariableRecord:
    """The record of ``<ScalarVariable>`` ``sv``: its own attributes first, then those of
    its declared type (``types``: name -> the attributes of its type element)."""
    a = dict(sv.attrib)
    name = a.get("name")
    value = next((c for c in sv if c.tag in _TYPES), None)
    if value is None:
        raise DescriptionError(f"variable '{name}' (line {sv.sourceline}) has no type element")
    own = dict(value.attrib)
    declared = own.get("declaredType")
    dt = types.get(declared, None) if declared is not None else _NO_TYPE
    if dt is None:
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
    try:
        vr = int(a.get("valueReference"))
    except (TypeError, ValueError):
        raise DescriptionError(f"variable '{name}' (line {sv.sourceline}): valueReference "
                               f"{a.get('valueReference')!r} is not a number") from None
    # an empty attribute of the variable counts as not given: the type's applies
    real = t == "Real"
    if t in ("Real", "Integer", "Enumeration"):
        lo, hi = own.get("min") or dt.get("min"), own.get("max") or dt.get("max")
    else:
        lo, hi = dt.get("min"), dt.get("max")
    unit = (own.get("unit") or dt.get("unit")) if real else None
    return VariableRecord(
        name, vr, t, causality, variability, initial, unit,
        (own.get("displayUnit") or dt.get("displayUnit")) if real else None,
        _number(lo), _number(hi),
        _number(own.get("nominal") or dt.get("nominal")) if real else None,
        own.get("start"), a.get("description"), declared,
        units.get(unit) if unit else None)


def _unknown(u, variables: list) -> Unknown:
    def var(index: str):
        try:
            i = int(index)
            if i < 1:
                raise IndexError
            return variables[i - 1]
        except (ValueError, IndexError):
            raise DescriptionError(f"<Unknown> (line {u.sourceline}): no variable of index "
                                   f"{index!r}") from None

    deps = u.get("dependencies")
    return Unknown(var(u.get("index")),
                   None if deps is None else [var(d) for d in deps.split()])


def _number(text) -> float | None:
    if text is None or text == "":
        return None
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def _int(el, key: str, default: int) -> int:
    text = el.get(key)
    try:
        return int(text) if text not in (None, "") else default
    except ValueError:
        raise DescriptionError(f"<{el.tag}> (line {el.sourceline}): {key}={text!r} is not "
                               "an integer") from None


def _float(el, key: str, default: float) -> float:
    text = el.get(key)
    try:
        return float(text) if text not in (None, "") else default
    except ValueError:
        raise DescriptionError(f"<{el.tag}> (line {el.sourceline}): {key}={text!r} is not "
                               "a number") from None
