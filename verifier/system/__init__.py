"""System structure of the co-simulation in SSP 1.0: reader, writer, the closed loop."""

from .closed_loop import (COMPONENTS, CONNECTIONS, SYSTEM_NAME, closed_loop_parameters, export_ssp,
                          structure_from_fmus)
from .model import Component, Connection, Connector, Parameter, SystemStructure, Unit
from .ssp_read import read_ssp
from .ssp_write import write_ssp

__all__ = ["read_ssp", "write_ssp", "export_ssp", "closed_loop_parameters", "structure_from_fmus", "SystemStructure",
           "Component", "Connection", "Connector", "Parameter", "Unit", "COMPONENTS",
           "CONNECTIONS", "SYSTEM_NAME"]
