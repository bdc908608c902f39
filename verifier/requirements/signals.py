"""Which signals exist and in which unit: read from the FMUs' ``modelDescription.xml``.

A requirement names ``component.variable`` (``plant.x_t``); the component is the instance
name in the SSP, the variable a ScalarVariable of that component's FMU, and its unit the
FMU's declared unit. A catalogue can also come from a log (its channel schemas) or from the
``csv:`` block of a requirement file.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError, ToolError
from ..names import did_you_mean
from ..system.ssp_package import SspPackage
from ..system.ssp_read import SSD_NAME
from ..system.variables import BASE_UNITS, read_variables
from ..units import fmi_unit_to_pint  # noqa: F401  (also imported from here by older callers)

@dataclass(frozen=True)
class SignalInfo:
    """One variable that can be named in a requirement. ``unit`` is pint-readable
    (``""`` for dimensionless); ``type`` is Real, Integer or Boolean."""

    name: str
    unit: str
    type: str = "Real"
    causality: str = "output"
    description: str = ""


class SignalCatalog:
    """Name -> :class:`SignalInfo`, with a did-you-mean lookup for error messages."""

    def __init__(self, signals: dict[str, SignalInfo] | None = None, origin: str = ""):
        self.signals = dict(signals or {})
        self.origin = origin

    def __contains__(self, name: str) -> bool:
        return name in self.signals

    def __getitem__(self, name: str) -> SignalInfo:
        return self.signals[name]

    def __len__(self) -> int:
        return len(self.signals)

    def names(self) -> list[str]:
        """The signal names, sorted."""
        return sorted(self.signals)

    def suggestion(self, name: str) -> str:
        """A " (did you mean '...'?)" hint for the unknown signal ``name`` (also for a misspelt
        component), or ''."""
        hint = did_you_mean(name, self.names())
        if not hint:  # a misspelt component: try the variable part alone
            var = name.rpartition(".")[2]
            by_var = {n.rpartition(".")[2]: n for n in self.names()}
            hit = did_you_mean(var, by_var)
            if hit:   # name the full signal, not just its variable
                best = hit[len(" (did you mean '"):-len("'?)")]
                hint = did_you_mean(by_var[best], [by_var[best]])
        return hint

    def lookup(self, name: str, error) -> SignalInfo:
        """The signal ``name``; ``error(msg)`` builds the exception when it is unknown."""
        if name in self.signals:
            return self.signals[name]
        origin = f" in {self.origin}" if self.origin else ""
        raise error(f"unknown signal '{name}'{origin}{self.suggestion(name)}")


def variables_from_model_description(xml_text: bytes | str, component: str) -> dict[str, SignalInfo]:
    """Every ScalarVariable of one FMU as ``component.name`` -> :class:`SignalInfo`, from the
    typed records of :mod:`verifier.system.variables` (the unit through the variable's
    ``declaredType`` when it has none of its own)."""
    if isinstance(xml_text, str):
        xml_text = xml_text.encode("utf-8")
    return catalog_entries(read_variables(xml_text, f"'{component}'"), component)


def catalog_entries(records: dict, component: str) -> dict[str, SignalInfo]:
    """``component.name`` -> :class:`SignalInfo` of typed variable records; a unit pint
    cannot read by its name is spelt from its FMI ``BaseUnit``."""
    out: dict[str, SignalInfo] = {}
    for rec in records.values():
        if rec.type not in ("Real", "Integer", "Boolean", "Enumeration"):
            continue
        unit = rec.unit if rec.type == "Real" else None
        try:
            unit_text = fmi_unit_to_pint(unit)
        except Exception:
            # e.g. a noise density per sqrt(Hz), which has no BaseUnit: not usable in a bound
            unit_text = _base_unit_text(rec.unit_definition) or unit
        out[f"{component}.{rec.name}"] = SignalInfo(
            name=f"{component}.{rec.name}", unit=unit_text, type=rec.type,
            causality=rec.causality or "local", description=rec.description or "")
    return out


def _base_unit_text(definition) -> str | None:
    """Pint expression of an FMI unit from its ``BaseUnit`` exponents and factor (None when
    the model description gives no BaseUnit for it)."""
    if definition is None or definition.exponents is None:
        return None
    parts = [f"{definition.factor!r}"]
    parts += [f"{key}^{exp}" for key, exp in zip(BASE_UNITS, definition.exponents) if exp]
    return "*".join(parts)


def catalog_from_fmus(fmus: dict[str, str | Path]) -> SignalCatalog:
    """Catalogue of component name -> FMU file (or unpacked FMU directory)."""
    signals: dict[str, SignalInfo] = {}
    for component, path in fmus.items():
        signals.update(variables_from_model_description(_read_md(Path(path)), component))
    return SignalCatalog(signals, origin="the FMUs' modelDescription")


def _read_md(path: Path) -> bytes:
    if path.is_dir():
        return (path / "modelDescription.xml").read_bytes()
    try:
        with zipfile.ZipFile(path) as z:
            return z.read("modelDescription.xml")
    except (OSError, KeyError, zipfile.BadZipFile) as exc:
        raise ToolError(f"cannot read modelDescription.xml from {path}: {exc}") from None


def catalog_from_ssp(path: str | Path) -> SignalCatalog:
    """Catalogue of an SSP 1.0 file: each ssd:Component's instance name and its FMU.

    The package is opened with the SSP reader's checks (a regular file, a zip, no entry
    outside the package, bounded sizes), so a device or a hostile package is refused before
    anything is read; every failure is an :class:`InputError` naming the package."""
    path = Path(path)
    if not path.exists():
        raise InputError("no such SSP file", file=str(path))
    pkg = SspPackage(path)
    try:
        if not pkg.is_zip:
            raise InputError("a system for requirements must be an .ssp zip file, not a "
                             "folder", file=str(path))
        try:
            ssd = ET.fromstring(pkg.read(SSD_NAME))
        except ET.ParseError as exc:
            raise InputError(f"malformed XML: {exc}", file=f"{path}!/{SSD_NAME}") from None
        signals: dict[str, SignalInfo] = {}
        for comp in ssd.iter():
            if not comp.tag.endswith("}Component") and comp.tag != "Component":
                continue
            name, source = comp.get("name"), comp.get("source", "")
            if not name or not source:
                continue
            if source not in pkg.names():
                raise InputError(f"component '{name}': source '{source}' is not a file in "
                                 "the package", file=f"{path}!/{SSD_NAME}")
            try:
                with pkg.open(source) as member, zipfile.ZipFile(member) as fmu:
                    md = fmu.read("modelDescription.xml")
            except KeyError:
                raise InputError(f"component '{name}': {source} has no modelDescription.xml",
                                 file=str(path)) from None
            except (OSError, zipfile.BadZipFile, EOFError) as exc:
                raise InputError(f"component '{name}': {source} is not an FMU (zip): {exc}",
                                 file=str(path)) from None
            signals.update(variables_from_model_description(md, name))
    finally:
        pkg.close()
    return SignalCatalog(signals, origin=f"the system {path.name}")


def catalog_for(rf) -> SignalCatalog:
    """:func:`default_catalog` of a requirement file's ``system:``; a system that cannot be
    read is reported at the file's ``system:`` line, with the package's own message."""
    try:
        return default_catalog(rf.system)
    except (InputError, ToolError) as exc:
        if rf.system is None:
            raise
        raise InputError(f"cannot use the system: {exc}", file=str(rf.path),
                         line=rf.node.line("system"), field="system") from None


def catalog_from_units(units: dict[str, str], origin: str, types: dict[str, str] | None = None
                       ) -> SignalCatalog:
    """Catalogue from ``{signal: unit}`` (a log's channel schemas, a CSV declaration)."""
    types = types or {}
    return SignalCatalog({n: SignalInfo(n, fmi_unit_to_pint(u) if u else "", types.get(n, "Real"))
                          for n, u in units.items()}, origin=origin)


DEFAULT_SSP = Path("fmus/build/BalancingRobot.ssp")


def default_catalog(system: str | Path | None = None) -> SignalCatalog:
    """Catalogue of ``system`` (an .ssp), or of the default closed loop: its built SSP when
    ``verify build`` has written it, else the modelDescription.xml texts generated from the
    same Python specs the build uses (so checking a file needs no compiler)."""
    from .loader import NAMED_SYSTEMS
    if system in NAMED_SYSTEMS:
        key = f"specs-{system}"
        if key not in _CACHE:
            from ..system.closed_loop import system_plant
            _CACHE[key] = catalog_from_specs(plant=system_plant(str(system)))
        return _CACHE[key]
    if system is not None:
        return catalog_from_ssp(system)
    if DEFAULT_SSP.exists():
        return catalog_from_ssp(DEFAULT_SSP)
    if "specs" not in _CACHE:   # the specs need a controller design: once per process
        _CACHE["specs"] = catalog_from_specs()
    return _CACHE["specs"]


_CACHE: dict[str, SignalCatalog] = {}


def catalog_from_specs(vehicle=None, design=None, plant: str = "Plant") -> SignalCatalog:
    """Catalogue of the default closed loop from the FMU specs (no build needed); ``plant``:
    the FMU model of the ``plant`` component (PlantHiFi for ``system: hifi``)."""
    try:
        from ..fmubuild.builder import model_spec, resolve_design, resolve_vehicle
        from ..fmubuild.model_description import model_description_xml
        from ..system.closed_loop import COMPONENTS
    except ImportError as exc:
        raise ToolError(f"the FMU specs are not available: {exc}") from None
    vehicle = resolve_vehicle(vehicle)
    signals: dict[str, SignalInfo] = {}
    for instance, model in COMPONENTS.items():
        model = plant if instance == "plant" else model
        try:
            spec = model_spec(model, vehicle, resolve_design(vehicle, design)
                              if model == "Controller" else None)
        except (ImportError, AttributeError) as exc:
            raise ToolError(f"the {model} FMU spec is not available: {exc}") from None
        xml = model_description_xml(spec, "{00000000-0000-0000-0000-000000000000}", [])
        signals.update(variables_from_model_description(xml.encode("utf-8"), instance))
    return SignalCatalog(signals, origin="the FMUs' modelDescription")
