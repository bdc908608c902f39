"""The FMI 2.0 C headers the FMUs are compiled against: the copies shipped with fmpy.

Kept apart from the builder so that finding them (for the FMU cache's key, on every run
that uses the default system) does not import fmpy: its package folder is located with
:func:`importlib.util.find_spec`, which does not execute the package.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from ..errors import ToolError

FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")


def fmi_headers_dir() -> Path:
    """Folder of the FMI 2.0 headers shipped with fmpy; ToolError if they are not there."""
    spec = importlib.util.find_spec("fmpy")
    if spec is None or not spec.submodule_search_locations:
        raise ToolError("the FMI 2.0 headers come with fmpy, which is not installed")
    path = Path(list(spec.submodule_search_locations)[0]).resolve() / "c-code"
    if not (path / FMI_HEADERS[0]).is_file():
        raise ToolError(f"the FMI 2.0 headers were not found in {path} (fmpy installation)")
    return path
