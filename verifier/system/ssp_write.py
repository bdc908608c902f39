"""Write a :class:`SystemStructure` as an SSP 1.0 package.

Layout: ``SystemStructure.ssd`` at the root, every FMU under ``resources/<Model>.fmu``, and
one parameter set per component in ``resources/<component>.ssv`` bound with a component-level
``ssd:ParameterBinding`` (names are the FMU variable names; engines such as ecos read only
component-level bindings). Prefixes are the standard ``ssd:``, ``ssc:``, ``ssv:`` because some
engines match them literally. The zip is deterministic (fixed order and timestamps), so the
same inputs give the same bytes and the same SHA-256.
"""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path

from lxml import etree

from ..errors import ToolError
from .model import FMU_TYPE, NS_SSC, NS_SSD, NS_SSV, SSV_TYPE, SystemStructure, Unit
from .ssp_read import SSD_NAME

_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
DEFAULT_PARAMETER_SET = "default"


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def _num(value: float) -> str:
    value = float(value)
    if value != value or value in (float("inf"), float("-inf")):
        raise ToolError(f"cannot write a non-finite parameter value {value!r} to SSV")
    return repr(value)


def _value_attrs(ptype: str, value) -> str:
    if ptype == "Real":
        return _num(value)
    if ptype == "Integer":
        return str(int(value))
    return "true" if bool(value) else "false"


def _units_element(parent, tag_ns: str, units: list[Unit]):
    block = etree.SubElement(parent, _q(tag_ns, "Units"))
    for u in units:
        el = etree.SubElement(block, _q(NS_SSC, "Unit"), name=u.name)
        attrs = {k: str(v) for k, v in u.exponents.items() if v}
        if u.factor != 1.0:
            attrs["factor"] = _num(u.factor)
        if u.offset != 0.0:
            attrs["offset"] = _num(u.offset)
        etree.SubElement(el, _q(NS_SSC, "BaseUnit"), attrs)
    return block


def ssd_bytes(system: SystemStructure, sources: dict[str, str],
              ssv_sources: dict[str, str]) -> bytes:
    """The ``SystemStructure.ssd`` text. ``sources``: component -> package path of its FMU;
    ``ssv_sources``: component -> package path of its parameter set (if any)."""
    root = etree.Element(_q(NS_SSD, "SystemStructureDescription"),
                         nsmap={"ssd": NS_SSD, "ssc": NS_SSC, "ssv": NS_SSV})
    root.set("version", "1.0")
    root.set("name", system.name)
    sys_el = etree.SubElement(root, _q(NS_SSD, "System"), name=system.name)
    elements = etree.SubElement(sys_el, _q(NS_SSD, "Elements"))
    for comp in system.components.values():
        c_el = etree.SubElement(elements, _q(NS_SSD, "Component"), name=comp.name,
                                type=FMU_TYPE, source=sources[comp.name])
        if comp.connectors:
            conns = etree.SubElement(c_el, _q(NS_SSD, "Connectors"))
            for con in comp.connectors.values():
                k = etree.SubElement(conns, _q(NS_SSD, "Connector"), name=con.name,
                                     kind=con.kind)
                if con.type:
                    t = etree.SubElement(k, _q(NS_SSC, con.type))
                    if con.type == "Real" and con.unit:
                        t.set("unit", con.unit)
        if comp.name in ssv_sources:
            binds = etree.SubElement(c_el, _q(NS_SSD, "ParameterBindings"))
            etree.SubElement(binds, _q(NS_SSD, "ParameterBinding"), type=SSV_TYPE,
                             source=ssv_sources[comp.name])
    if system.connections:
        conns = etree.SubElement(sys_el, _q(NS_SSD, "Connections"))
        for c in system.connections:
            el = etree.SubElement(conns, _q(NS_SSD, "Connection"), startElement=c.start_element,
                                  startConnector=c.start_connector, endElement=c.end_element,
                                  endConnector=c.end_connector)
            if c.factor != 1.0 or c.offset != 0.0:
                etree.SubElement(el, _q(NS_SSC, "LinearTransformation"),
                                 factor=_num(c.factor), offset=_num(c.offset))
    if system.units:
        _units_element(root, NS_SSD, list(system.units.values()))
    if system.start_time is not None or system.stop_time is not None:
        exp = etree.SubElement(root, _q(NS_SSD, "DefaultExperiment"))
        if system.start_time is not None:
            exp.set("startTime", _num(system.start_time))
        if system.stop_time is not None:
            exp.set("stopTime", _num(system.stop_time))
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def ssv_bytes(name: str, parameters, units: dict[str, Unit]) -> bytes:
    """An ``ssv:ParameterSet`` with the given :class:`Parameter` values."""
    root = etree.Element(_q(NS_SSV, "ParameterSet"), nsmap={"ssv": NS_SSV, "ssc": NS_SSC})
    root.set("version", "1.0")
    root.set("name", name)
    params = etree.SubElement(root, _q(NS_SSV, "Parameters"))
    used = []
    for p in parameters:
        el = etree.SubElement(params, _q(NS_SSV, "Parameter"), name=p.name)
        v = etree.SubElement(el, _q(NS_SSV, p.type), value=_value_attrs(p.type, p.value))
        if p.type == "Real" and p.unit:
            v.set("unit", p.unit)
            if p.unit in units and units[p.unit] not in used:
                used.append(units[p.unit])
    if used:
        _units_element(root, NS_SSV, used)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def write_ssp(system: SystemStructure, out_path: str | Path, *,
              parameter_set: str = DEFAULT_PARAMETER_SET) -> Path:
    """Write ``system`` to ``out_path`` (``.ssp``). Every component needs ``fmu_path``.

    FMUs are stored as ``resources/<file name>``; the file appears atomically (written to a
    temporary name, then renamed).
    """
    out_path = Path(out_path)
    sources: dict[str, str] = {}
    files: list[tuple[str, bytes]] = []
    seen: dict[str, Path] = {}
    for comp in system.components.values():
        if comp.fmu_path is None:
            raise ToolError(f"component {comp.name} has no FMU file")
        member = f"resources/{Path(comp.fmu_path).name}"
        if member in seen and seen[member] != Path(comp.fmu_path):
            member = f"resources/{comp.name}/{Path(comp.fmu_path).name}"
        if member not in seen:
            try:
                files.append((member, Path(comp.fmu_path).read_bytes()))
            except OSError as exc:
                raise ToolError(f"cannot read {comp.fmu_path}: {exc.strerror}") from None
            seen[member] = Path(comp.fmu_path)
        sources[comp.name] = member
    ssv_sources: dict[str, str] = {}
    for comp in system.components.values():
        if comp.parameters:
            member = f"resources/{comp.name}.ssv"
            files.append((member, ssv_bytes(parameter_set, comp.parameters.values(),
                                            system.units)))
            ssv_sources[comp.name] = member
    files.insert(0, (SSD_NAME, ssd_bytes(system, sources, ssv_sources)))

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in files:
            info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
            # FMUs are zips already: store them; compress the XML
            info.compress_type = zipfile.ZIP_STORED if name.endswith(".fmu") \
                else zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, data)
    tmp = out_path.with_name(out_path.name + ".tmp")
    try:
        out_path.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_bytes(buf.getvalue())
        os.replace(tmp, out_path)
    except OSError as exc:
        raise ToolError(f"cannot write {out_path}: {exc.strerror}") from None
    return out_path
