"""Read an SSP 1.0 package (``.ssp`` zip or a directory) into a :class:`SystemStructure`.

Accepted: one ``ssd:System`` of FMU components (``application/x-fmu-sharedlibrary``, FMI 2.0
co-simulation checked later against the model description), connectors typed Real, Integer or
Boolean (or untyped: the type comes from the FMU), connections between component connectors
with an optional ``ssc:LinearTransformation``, parameter bindings from SSV files or inline
``ssv:ParameterSet`` (component or system level, with ``prefix``), ``ssd:Units`` and
``ssd:DefaultExperiment``. Elements are matched by namespace, not by prefix.

Hostile packages are refused before anything is written: an entry name that is absolute or
has a ``..`` component, a symbolic link, a member beyond the size bounds, a component name
that is not a plain folder name; FMUs are copied only to new files inside the extraction
folder.

Refused with an :class:`InputError` that names the element and its line: nested systems,
signal dictionaries, non-FMU components, parameter mappings, String/Enumeration/Binary
connections or parameters, mapping transformations, malformed XML or attributes.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

from lxml import etree

from ..errors import InputError
from ..names import did_you_mean
from .model import (FMU_TYPE, NS_SSB, NS_SSC, NS_SSD, NS_SSM, NS_SSV, SSV_TYPE, TYPES, Component,
                    Connection, Connector, Parameter, SystemStructure, Unit)
from .ssp_package import SspPackage, resolve_member, unsafe_component_name_reason

SSD_NAME = "SystemStructure.ssd"
_PREFIX = {NS_SSD: "ssd", NS_SSC: "ssc", NS_SSV: "ssv", NS_SSM: "ssm", NS_SSB: "ssb"}
_KINDS = ("input", "output", "parameter", "calculatedParameter", "inout")


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def _label(el) -> str:
    """``ssd:Connection`` style name of an element, whatever prefix the file used."""
    qn = etree.QName(el)
    return f"{_PREFIX.get(qn.namespace, qn.namespace or '')}:{qn.localname}".lstrip(":")


class _Doc:
    """One XML file of the package, for error messages with file:line."""

    def __init__(self, file: str, data: bytes):
        self.file = file
        try:
            self.root = etree.fromstring(data, parser=etree.XMLParser(resolve_entities=False,
                                                                       no_network=True))
        except etree.XMLSyntaxError as exc:
            raise InputError(f"malformed XML: {exc.msg}", file=file,
                             line=exc.lineno) from None

    def error(self, el, message: str) -> InputError:
        name = el.get("name")
        what = _label(el) + (f" '{name}'" if name else "")
        return InputError(f"{what}: {message}", file=self.file, line=el.sourceline)

    def where(self, el) -> str:
        return f"{self.file}:{el.sourceline}"

    def attr(self, el, name: str, *, required=True, default=None):
        value = el.get(name)
        if value is None:
            if required:
                raise self.error(el, f"missing attribute '{name}'")
            return default
        return value

    def float_attr(self, el, name: str, default=None) -> float | None:
        value = el.get(name)
        if value is None:
            return default
        try:
            return float(value)
        except ValueError:
            raise self.error(el, f"attribute {name}='{value}' is not a number") from None


def read_ssp(path: str | Path, extract_dir: str | Path | None = None) -> SystemStructure:
    """Read the SSP at ``path``; FMUs are extracted to ``extract_dir`` (default: a new
    temporary directory) and their paths stored in ``Component.fmu_path``."""
    path = Path(path)
    if not path.exists():
        raise InputError("no such SSP file", file=str(path))
    pkg = SspPackage(path)
    try:
        names = pkg.names()
        if SSD_NAME not in names:
            raise InputError(f"no {SSD_NAME} in the package", file=str(path))
        ssd_file = f"{path}!/{SSD_NAME}" if not path.is_dir() else str(path / SSD_NAME)
        doc = _Doc(ssd_file, pkg.read(SSD_NAME, ssd_file))
        out = Path(extract_dir) if extract_dir else Path(tempfile.mkdtemp(prefix="ssp-"))
        return _read(doc, pkg, names, out, str(path))
    finally:
        pkg.close()


def _read(doc: _Doc, pkg: SspPackage, names: set[str], out_dir: Path, source: str):
    root = doc.root
    if root.tag != _q(NS_SSD, "SystemStructureDescription"):
        raise doc.error(root, f"root element must be ssd:SystemStructureDescription in "
                        f"namespace {NS_SSD}")
    version = doc.attr(root, "version")
    if version != "1.0":
        raise doc.error(root, f"unsupported SSP version '{version}' (only 1.0)")
    systems = root.findall(_q(NS_SSD, "System"))
    if len(systems) != 1:
        raise doc.error(root, "needs exactly one ssd:System")
    sys_el = systems[0]
    system = SystemStructure(name=doc.attr(sys_el, "name"), source=source)

    for u in root.findall(f"{_q(NS_SSD, 'Units')}/{_q(NS_SSC, 'Unit')}"):
        system.units[doc.attr(u, "name")] = _unit(doc, u)

    exp = root.find(_q(NS_SSD, "DefaultExperiment"))
    if exp is not None:
        system.start_time = doc.float_attr(exp, "startTime")
        system.stop_time = doc.float_attr(exp, "stopTime")

    for child in sys_el:
        if not isinstance(child.tag, str):
            continue  # comments
        if child.tag == _q(NS_SSD, "SignalDictionaries"):
            raise doc.error(child, "signal dictionaries are not supported")

    elements = sys_el.find(_q(NS_SSD, "Elements"))
    system_connectors = {c.name: c for c in _connectors(doc, sys_el)}
    for el in (elements if elements is not None else []):
        if not isinstance(el.tag, str):
            continue
        if el.tag == _q(NS_SSD, "System"):
            raise doc.error(el, "nested systems are not supported (flatten the system)")
        if el.tag == _q(NS_SSD, "SignalDictionaryReference"):
            raise doc.error(el, "signal dictionary references are not supported")
        if el.tag != _q(NS_SSD, "Component"):
            raise doc.error(el, "unexpected element in ssd:Elements")
        # the name becomes a folder of the extraction: checked before anything is written
        cname = doc.attr(el, "name")
        reason = unsafe_component_name_reason(cname)
        if reason is not None:
            raise doc.error(el, f"component name {reason} (it names a folder)")
        if cname in system.components:
            raise doc.error(el, "duplicate component name")
        comp = _component(doc, el, pkg, names, out_dir)
        system.components[comp.name] = comp

    # system-level parameter bindings: hierarchical names component.variable
    for binding_params in _bindings(doc, sys_el, pkg, names):
        for p in binding_params:
            comp_name, _, var = p.name.partition(".")
            if comp_name in system.components and var:
                p.name = var
                system.components[comp_name].parameters[var] = p
            else:
                system.warnings.append(f"{p.where}: parameter '{p.name}' matches no component "
                                       "variable; ignored")

    conns = sys_el.find(_q(NS_SSD, "Connections"))
    for c in (conns if conns is not None else []):
        if not isinstance(c.tag, str):
            continue
        if c.tag != _q(NS_SSD, "Connection"):
            raise doc.error(c, "unexpected element in ssd:Connections")
        conn = _connection(doc, c, system, system_connectors)
        if conn is not None:
            system.connections.append(conn)
    return system


def _unit(doc: _Doc, u) -> Unit:
    base = u.find(_q(NS_SSC, "BaseUnit"))
    if base is None:
        raise doc.error(u, "missing ssc:BaseUnit")
    exps = {}
    for key in ("kg", "m", "s", "A", "K", "mol", "cd", "rad"):
        value = base.get(key)
        if value is not None:
            try:
                exps[key] = int(value)
            except ValueError:
                raise doc.error(base, f"exponent {key}='{value}' is not an integer") from None
    return Unit(doc.attr(u, "name"), exps, doc.float_attr(base, "factor", 1.0),
                doc.float_attr(base, "offset", 0.0))


def _connectors(doc: _Doc, el) -> list[Connector]:
    out = []
    block = el.find(_q(NS_SSD, "Connectors"))
    for c in (block if block is not None else []):
        if not isinstance(c.tag, str):
            continue
        if c.tag != _q(NS_SSD, "Connector"):
            raise doc.error(c, "unexpected element in ssd:Connectors")
        kind = doc.attr(c, "kind")
        if kind not in _KINDS:
            raise doc.error(c, f"kind='{kind}' is not one of {', '.join(_KINDS)}")
        ctype = unit = None
        for t in c:
            if not isinstance(t.tag, str):
                continue
            qn = etree.QName(t)
            if qn.namespace == NS_SSC and qn.localname in ("Real", "Integer", "Boolean",
                                                             "String", "Enumeration", "Binary"):
                ctype = qn.localname
                unit = t.get("unit") if ctype == "Real" else None
        out.append(Connector(doc.attr(c, "name"), kind, ctype, unit, doc.where(c)))
    return out


def _component(doc: _Doc, el, pkg: SspPackage, names: set[str], out_dir: Path) -> Component:
    name = doc.attr(el, "name")
    ctype = el.get("type", FMU_TYPE)
    if ctype != FMU_TYPE:
        raise doc.error(el, f"component type '{ctype}' is not supported (only FMUs, {FMU_TYPE})")
    impl = el.get("implementation", "any")
    if impl not in ("any", "CoSimulation"):
        raise doc.error(el, f"implementation='{impl}' is not supported (co-simulation only)")
    source = doc.attr(el, "source")
    member = resolve_member(names, source)
    if member is None:
        raise doc.error(el, f"source '{source}' is not a file inside the package")
    comp = Component(name=name, source=member, where=doc.where(el))
    for c in _connectors(doc, el):
        if c.name in comp.connectors:
            raise InputError(f"ssd:Connector '{c.name}': duplicate connector of component "
                             f"'{name}'", file=doc.file, line=int(c.where.rsplit(":", 1)[1]))
        comp.connectors[c.name] = c
    for params in _bindings(doc, el, pkg, names):
        for p in params:
            comp.parameters[p.name] = p
    comp.fmu_path = pkg.extract(member, out_dir / "resources" / name) \
        if pkg._zip is not None else pkg.path / member
    return comp


def _bindings(doc: _Doc, el, pkg: SspPackage, names: set[str]) -> list[list[Parameter]]:
    """Parameter lists of each ssd:ParameterBinding of ``el``, later bindings win."""
    out = []
    block = el.find(_q(NS_SSD, "ParameterBindings"))
    for b in (block if block is not None else []):
        if not isinstance(b.tag, str):
            continue
        if b.tag != _q(NS_SSD, "ParameterBinding"):
            raise doc.error(b, "unexpected element in ssd:ParameterBindings")
        btype = b.get("type", SSV_TYPE)
        if btype != SSV_TYPE:
            raise doc.error(b, f"parameter binding type '{btype}' is not supported "
                            f"(only {SSV_TYPE})")
        if b.find(_q(NS_SSD, "ParameterMapping")) is not None:
            raise doc.error(b.find(_q(NS_SSD, "ParameterMapping")),
                            "parameter mappings are not supported")
        prefix = b.get("prefix", "")
        inline = b.find(f"{_q(NS_SSD, 'ParameterValues')}/{_q(NS_SSV, 'ParameterSet')}")
        source = b.get("source")
        if inline is not None:
            set_doc, set_el = doc, inline
        elif source is not None:
            member = resolve_member(names, source)
            if member is None:
                raise doc.error(b, f"source '{source}' is not a file inside the package")
            set_file = f"{doc.file.rsplit('!/', 1)[0]}!/{member}"
            set_doc = _Doc(set_file, pkg.read(member, set_file))
            set_el = set_doc.root
            if set_el.tag != _q(NS_SSV, "ParameterSet"):
                raise set_doc.error(set_el, f"root element must be ssv:ParameterSet in "
                                    f"namespace {NS_SSV}")
        else:
            raise doc.error(b, "needs a 'source' attribute or inline ssd:ParameterValues")
        params = []
        for p in set_el.findall(f"{_q(NS_SSV, 'Parameters')}/{_q(NS_SSV, 'Parameter')}"):
            name = set_doc.attr(p, "name")
            if prefix:
                if not name.startswith(prefix):
                    continue
                name = name[len(prefix):]
            params.append(_parameter(set_doc, p, name))
        out.append(params)
    return out


def _parameter(doc: _Doc, p, name: str) -> Parameter:
    for t in p:
        if not isinstance(t.tag, str):
            continue
        qn = etree.QName(t)
        if qn.namespace != NS_SSV:
            continue
        if qn.localname in ("String", "Enumeration", "Binary"):
            raise doc.error(p, f"{qn.localname} parameters are not supported")
        if qn.localname not in TYPES:
            continue
        raw = doc.attr(t, "value")
        try:
            if qn.localname == "Real":
                value = float(raw)
            elif qn.localname == "Integer":
                value = int(raw)
            else:
                if raw not in ("true", "false", "1", "0"):
                    raise ValueError
                value = raw in ("true", "1")
        except ValueError:
            raise doc.error(p, f"value '{raw}' is not a valid {qn.localname}") from None
        if qn.localname == "Real" and not math.isfinite(value):
            raise doc.error(p, f"value '{raw}' is not finite")
        return Parameter(name, qn.localname, value, t.get("unit"), doc.where(p))
    raise doc.error(p, "needs a ssv:Real, ssv:Integer or ssv:Boolean value")


def _connection(doc: _Doc, c, system: SystemStructure, system_connectors) -> Connection | None:
    se = c.get("startElement")
    ee = c.get("endElement")
    sc = doc.attr(c, "startConnector")
    ec = doc.attr(c, "endConnector")
    label = f"{se or '<system>'}.{sc} -> {ee or '<system>'}.{ec}"

    def err(msg):
        return InputError(f"ssd:Connection {label}: {msg}", file=doc.file, line=c.sourceline)

    for elem, conn_name in ((se, sc), (ee, ec)):
        if elem is None:
            if conn_name not in system_connectors:
                raise err(f"the system has no connector '{conn_name}'")
        elif elem not in system.components:
            raise err(f"unknown element '{elem}'{did_you_mean(elem, system.components)}")
    if se is None or ee is None:
        # a system-level connector: an output of the system is an alias, an input has no
        # source inside this file; both are reported and otherwise ignored
        system.warnings.append(f"{doc.where(c)}: connection {label} to a system connector "
                               "ignored")
        return None
    conn = Connection(se, sc, ee, ec, where=doc.where(c),
                      suppress_unit_conversion=c.get("suppressUnitConversion", "false")
                      in ("true", "1"))
    for t in c:
        if not isinstance(t.tag, str):
            continue
        qn = etree.QName(t)
        if qn.localname == "LinearTransformation" and qn.namespace in (NS_SSC, NS_SSD):
            conn.factor = doc.float_attr(t, "factor", 1.0)
            conn.offset = doc.float_attr(t, "offset", 0.0)
        elif qn.localname.endswith("MappingTransformation"):
            raise err(f"{qn.localname} is not supported")
    return conn
