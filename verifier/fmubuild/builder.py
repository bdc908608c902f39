"""Build the project's FMUs: spec -> modelDescription.xml + C header -> compile -> zip.

Each model folder ``fmus/<model>/`` holds ``spec.py`` (``spec(vehicle, design) -> ModelSpec``)
and ``model.c`` (its equations); ``fmus/glue/`` holds the FMI 2.0 glue shared by all.
"""

from __future__ import annotations

import importlib
import os
import tempfile
import warnings
from pathlib import Path


from ..errors import InputError, ToolError
from ..vehicle import Vehicle, load_vehicle
from .compiler import (compile_for_platform, find_compiler, host_platform, resolve_platforms,
                       zig_compiler)
from .fmi_headers import FMI_HEADERS, fmi_headers_dir
from .header import header_text
from .model_description import model_description_xml
from .models import FMUS_DIR, MODELS
from .package import write_fmu
from .spec import ModelSpec

GLUE_FILES = ("fmu_glue.c", "fmu_glue.h")
#: fmus/common/: model-side helpers several models include (shipped in every FMU's sources/)
COMMON_FILES = ("fmu_steps.h",)


class CompilerWarning(UserWarning):
    """The C compiler printed diagnostics while building an FMU."""


def resolve_vehicle(vehicle: Vehicle | str | os.PathLike | None) -> Vehicle:
    """``vehicle`` as a :class:`Vehicle`: itself, loaded from a file path, or the nominal
    vehicle when None."""
    if vehicle is None or isinstance(vehicle, Vehicle):
        return vehicle or load_vehicle()
    return load_vehicle(vehicle)


def resolve_design(vehicle: Vehicle, design=None):
    """The controller design whose numbers become the Controller's parameter start values."""
    if design is not None:
        return design
    from ..design import design_controller
    return design_controller(vehicle)


def model_spec(name: str, vehicle: Vehicle, design=None) -> ModelSpec:
    """The :class:`ModelSpec` of FMU ``name`` (a key of :data:`MODELS`)."""
    if name not in MODELS:
        raise InputError(f"unknown FMU {name!r}; expected one of {', '.join(MODELS)}")
    module = importlib.import_module(f"fmus.{MODELS[name].folder}.spec")
    spec = module.spec(vehicle, design)
    spec.check()
    return spec


def fmu_files(spec: ModelSpec, model_dir: Path) -> tuple[str, dict[str, bytes]]:
    """GUID and the text files of the FMU (modelDescription.xml and sources/)."""
    glue = {name: (FMUS_DIR / "glue" / name).read_text("utf-8") for name in GLUE_FILES}
    common = {name: (FMUS_DIR / "common" / name).read_text("utf-8") for name in COMMON_FILES}
    model_sources = {name: (model_dir / name).read_text("utf-8") for name in spec.sources}
    guid = spec.guid(*glue.values(), *common.values(), *model_sources.values())
    sources = {**glue, **common, **model_sources, "model_variables.h": header_text(spec, guid)}
    headers = fmi_headers_dir()
    for name in FMI_HEADERS:
        sources[name] = (headers / name).read_text("utf-8")
    c_files = sorted(name for name in sources if name.endswith(".c"))
    files = {"modelDescription.xml": model_description_xml(spec, guid, c_files).encode("utf-8")}
    files.update({f"sources/{name}": text.encode("utf-8") for name, text in sources.items()})
    return guid, files


def build_fmu(spec: ModelSpec, model_dir: Path, out_dir: Path,
              compiler: list[str] | None = None, platforms=None) -> Path:
    """Generate, compile and package one FMU into ``out_dir/<modelIdentifier>.fmu``.

    ``platforms``: FMI 2.0 platform folders to put binaries in (see :func:`build_fmus`).
    """
    _, files = fmu_files(spec, model_dir)
    ident = spec.model_identifier
    with tempfile.TemporaryDirectory(prefix=f"fmu-{ident}-") as tmp:
        src = Path(tmp) / "sources"
        src.mkdir()
        for name, data in files.items():
            if name.startswith("sources/"):
                (src / name.split("/", 1)[1]).write_bytes(data)
        c_files = sorted(n.split("/", 1)[1] for n in files if n.endswith(".c"))
        for folder in resolve_platforms(platforms):
            library, filename, diagnostics = compile_for_platform(src, c_files, ident, folder,
                                                                  compiler)
            if diagnostics:
                warnings.warn(f"{ident} ({folder}): {diagnostics}", CompilerWarning,
                              stacklevel=2)
            files[f"binaries/{folder}/{filename}"] = library
    return write_fmu(Path(out_dir) / f"{ident}.fmu", files)


def build_fmus(vehicle: Vehicle | str | os.PathLike | None = None, design=None,
               out_dir: str | os.PathLike = "fmus/build", *, models=None,
               compiler: list[str] | None = None, platforms=None) -> dict[str, Path]:
    """Build the FMUs of the closed loop and return ``{name: path}``.

    Parameters
    ----------
    vehicle : Vehicle, path or None
        Vehicle parameters (start values of the plant and sensor parameters); ``None`` loads
        the nominal vehicle of the paper.
    design : verifier.design.Design or None
        Controller design (start values of the controller gains and matrices); ``None`` runs
        :func:`verifier.design.design_controller` for ``vehicle``.
    out_dir : path
        Where ``Plant.fmu``, ``Sensors.fmu``, ``Controller.fmu`` and ``Scenario.fmu`` go.
    models : iterable of str, optional
        Subset of :data:`MODELS` to build (default: all).
    compiler : list of str, optional
        Compiler command for the host platform; default
        :func:`verifier.fmubuild.compiler.find_compiler`.
    platforms : str or iterable of str, optional
        FMI 2.0 platform folders to put binaries in: ``linux64``, ``win64`` (``<id>.dll``),
        ``darwin64`` (``<id>.dylib``, universal x86-64 + arm64), or ``"all"``; a string may
        list several separated by commas. Default: the host only (``linux64`` here). The host
        binary comes from the system compiler, the others from ``zig cc`` (PyPI package
        ``ziglang``, the ``cross`` extra); a missing ziglang is a ToolError before anything is
        compiled.
    """
    v = resolve_vehicle(vehicle)
    names = list(models) if models is not None else list(MODELS)
    for name in names:
        if name not in MODELS:
            raise InputError(f"unknown FMU {name!r}; expected one of {', '.join(MODELS)}")
    folders = resolve_platforms(platforms)
    # find every compiler first, so a missing one fails before any FMU is half built
    host = host_platform()
    argv = (compiler or find_compiler()) if host in folders else None
    for folder in folders:
        if folder != host:
            zig_compiler(folder)
    d = resolve_design(v, design) if "Controller" in names else design
    out = Path(out_dir)
    return {name: build_fmu(model_spec(name, v, d), MODELS[name].source_dir, out, argv, folders)
            for name in names}
