"""The project's closed-loop SSP when the user gives none: built once into a cache folder.

``verify build`` writes ``fmus/build/BalancingRobot.ssp``; when it has not been run, the
FMUs are built into ``$XDG_CACHE_HOME/balance-verifier/fmus-<key>`` (``~/.cache/...`` when
the variable is unset), where ``<key>`` is a SHA-256 of everything that determines the FMUs:
the model sources and specs (``fmus/``), the builder, the controller design and model code,
the nominal vehicle file, the SSP writer, the FMI headers, the C compiler and the versions of the numeric
packages the design uses. The same sources therefore give the same folder in every process,
and a changed source a new one (old folders are left for the user to delete).

The folder appears atomically: the FMUs are built into a temporary sibling which is renamed
into place. When several processes start at once (sweep workers), each may build, the first
rename wins and the others drop their copy and use the winner's, so no process ever sees a
half-built folder and nothing is left in /tmp.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

from ..cachedir import CACHE_ENV, cache_root  # noqa: F401  (CACHE_ENV: the variable tests set)

SSP_NAME = "BalancingRobot.ssp"
HIFI_SSP_NAME = "BalancingRobotHiFi.ssp"   # the same loop on PlantHiFi (system: hifi)
_PACKAGE = Path(__file__).resolve().parents[1]          # verifier/

#: source trees whose content determines the FMUs (relative to the repository root)
_INPUT_DIRS = ("fmus", "verifier/fmubuild", "verifier/design", "verifier/model", "verifier/system")
_INPUT_FILES = ("verifier/vehicle.py", "verifier/units.py", "verifier/data/vehicle.yaml")
_VERSIONED = ("fmpy", "numpy", "scipy", "control", "slycot")


def build_key() -> str:
    """SHA-256 (hex) of what determines the default FMUs (see the module docstring)."""
    # neither the builder (it imports fmpy) nor importlib.metadata: this runs at every start
    # of a run on the default system, to check the cached build
    from ..fmubuild.compiler import find_compiler, host_platform
    from ..fmubuild.fmi_headers import FMI_HEADERS, fmi_headers_dir
    from ..fmubuild.models import FMUS_DIR
    from ..versions import PackageNotFoundError, version

    root = FMUS_DIR.parent
    h = hashlib.sha256()

    def add(label: str, data: bytes) -> None:
        h.update(label.encode() + b"\0" + len(data).to_bytes(8, "little") + data)

    files = [root / f for f in _INPUT_FILES]
    for d in _INPUT_DIRS:
        files += [p for p in (root / d).rglob("*")
                  if p.is_file() and p.suffix in (".py", ".c", ".h", ".yaml")
                  and "build" not in p.relative_to(root / d).parts[:1]
                  and "__pycache__" not in p.parts]
    for p in sorted(set(files)):
        if p.is_file():
            add(p.relative_to(root).as_posix(), p.read_bytes())
    headers = fmi_headers_dir()
    for name in FMI_HEADERS:
        add(f"fmi/{name}", (headers / name).read_bytes())
    argv = find_compiler()
    add("compiler", " ".join([shutil.which(argv[0]) or argv[0], *argv[1:]]).encode())
    add("platform", host_platform().encode())
    add("python", sys.version.split()[0].encode())
    for pkg in _VERSIONED:
        try:
            add(pkg, version(pkg).encode())
        except PackageNotFoundError:
            add(pkg, b"-")
    return h.hexdigest()


def cached_ssp(root: Path | None = None, name: str = SSP_NAME) -> Path:
    """Path of the cached closed-loop SSP (``name``: SSP_NAME or HIFI_SSP_NAME), building the
    FMUs first if the folder for the current :func:`build_key` does not exist yet."""
    root = Path(root) if root is not None else cache_root()
    final = root / f"fmus-{build_key()[:16]}"
    ssp = final / name
    if ssp.is_file():
        return ssp
    from ..errors import ToolError
    try:
        root.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}-", dir=root))
    except OSError as exc:
        raise ToolError(f"cannot create the FMU cache folder in {root}: {exc.strerror}") \
            from None
    try:
        build_into(tmp)
        try:
            os.rename(tmp, final)
        except OSError:
            # another process renamed its copy first: use that one
            if not ssp.is_file():
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return ssp


def build_into(folder: Path) -> Path:
    """Build the FMUs and the closed-loop SSPs (Plant and PlantHiFi), with every parameter
    value as SSV (as ``verify build`` writes them), into ``folder``; returns the default one."""
    from ..fmubuild import build_fmus
    from ..system.closed_loop import closed_loop_parameters, export_ssp

    fmus = build_fmus(out_dir=folder)
    export_ssp(fmus, Path(folder) / HIFI_SSP_NAME, closed_loop_parameters(fmus, "hifi"),
               system="hifi")
    return export_ssp(fmus, Path(folder) / SSP_NAME, closed_loop_parameters(fmus))
