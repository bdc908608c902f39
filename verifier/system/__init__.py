"""System structure of the co-simulation in SSP 1.0: reader, writer, the closed loop.

The names below are imported on first use: a run reads an SSP and never writes one, and
importing the package for its reader should not import the writer (lxml's serialisation,
zipfile) nor the closed loop's build machinery.
"""

from importlib import import_module

#: public name -> module
_LAZY = {
    **dict.fromkeys(("COMPONENTS", "CONNECTIONS", "SYSTEM_NAME", "closed_loop_parameters",
                     "export_ssp", "structure_from_fmus"), ".closed_loop"),
    **dict.fromkeys(("Component", "Connection", "Connector", "Parameter", "SystemStructure",
                     "Unit"), ".model"),
    "read_ssp": ".ssp_read",
    "write_ssp": ".ssp_write",
}

__all__ = ["read_ssp", "write_ssp", "export_ssp", "closed_loop_parameters",
           "structure_from_fmus", "SystemStructure", "Component", "Connection", "Connector",
           "Parameter", "Unit", "COMPONENTS", "CONNECTIONS", "SYSTEM_NAME"]


def __getattr__(name):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    # the lazy names too, so completion and dir() show what the package offers
    return sorted({*globals(), *__all__})
