"""In-memory system structure: components (FMUs), connectors, connections, parameter values.

This is what an SSP 1.0 ``SystemStructure.ssd`` says once read, and what our writer turns
into one. ``where`` fields keep ``file:line`` and the element so later checks (against the
FMUs' model descriptions) can name the SSD element at fault.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: SSP 1.0 namespaces; some engines (ecos) match the literal prefixes ssd:, ssc:, ssv:
NS_SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
NS_SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
NS_SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS_SSM = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
NS_SSB = "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary"
PREFIXES = {"ssd": NS_SSD, "ssc": NS_SSC, "ssv": NS_SSV}

FMU_TYPE = "application/x-fmu-sharedlibrary"
SSV_TYPE = "application/x-ssp-parameter-set"
TYPES = ("Real", "Integer", "Boolean")


@dataclass
class Unit:
    """An SSC unit: SI value = factor * value + offset, with base-unit exponents."""

    name: str
    exponents: dict[str, int] = field(default_factory=dict)  #: kg m s A K mol cd rad
    factor: float = 1.0
    offset: float = 0.0

    def dimension(self) -> tuple:
        """Exponents as a comparable tuple; rad is dimensionless as in SI."""
        return tuple(self.exponents.get(k, 0) for k in ("kg", "m", "s", "A", "K", "mol", "cd"))


@dataclass
class Connector:
    name: str
    kind: str                      #: input | output | parameter | calculatedParameter | inout
    type: str | None = None        #: Real | Integer | Boolean | String | ... | None (from FMU)
    unit: str | None = None
    where: str = ""


@dataclass
class Parameter:
    """One parameter value bound to a component variable (in the variable's unit)."""

    name: str                       #: FMU variable name
    type: str                       #: Real | Integer | Boolean
    value: Any
    unit: str | None = None
    where: str = ""


@dataclass
class Component:
    name: str
    source: str                     #: path inside the SSP, e.g. resources/Plant.fmu
    connectors: dict[str, Connector] = field(default_factory=dict)
    parameters: dict[str, Parameter] = field(default_factory=dict)
    fmu_path: Path | None = None    #: extracted .fmu on disk (reader) or source file (writer)
    where: str = ""


@dataclass
class Connection:
    start_element: str
    start_connector: str
    end_element: str
    end_connector: str
    factor: float = 1.0             #: ssc:LinearTransformation (Real only)
    offset: float = 0.0
    suppress_unit_conversion: bool = False
    where: str = ""

    @property
    def start(self) -> str:
        return f"{self.start_element}.{self.start_connector}"

    @property
    def end(self) -> str:
        return f"{self.end_element}.{self.end_connector}"


@dataclass
class SystemStructure:
    name: str
    components: dict[str, Component] = field(default_factory=dict)
    connections: list[Connection] = field(default_factory=list)
    units: dict[str, Unit] = field(default_factory=dict)
    start_time: float | None = None
    stop_time: float | None = None
    source: str = ""                #: the .ssp path it was read from
    warnings: list[str] = field(default_factory=list)
