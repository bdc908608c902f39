"""Minimal C FMUs of tests/fmus/ compiled for the tests (no test here). They are written
against the FMI headers only, so they stand for FMUs from other tools; each uses features the
Modelica Reference FMUs use (see the C files)."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

FMPY_INCLUDE = Path(__import__("fmpy").__file__).parent / "c-code"
HERE = Path(__file__).parent / "fmus"


def build_c_fmu(source: str, out_dir: Path, *, name: str | None = None,
                defines: tuple[str, ...] = (), model_description: str | None = None) -> Path:
    """``out_dir/NAME.fmu`` compiled from ``tests/fmus/SOURCE.c`` (with ``-D`` ``defines``)
    and described by ``tests/fmus/NAME.xml`` (or the given text); NAME defaults to SOURCE.
    The binary is named for the modelIdentifier, NAME capitalised."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        import pytest
        pytest.skip("no C compiler for the test FMUs")
    name = name or source
    ident = name.capitalize()
    out_dir = Path(out_dir)
    work = out_dir / f"_{name}"
    work.mkdir(parents=True, exist_ok=True)
    so = work / f"{ident}.so"
    subprocess.run([cc, "-shared", "-fPIC", "-O2", "-Wall", *(f"-D{d}" for d in defines),
                    f"-I{FMPY_INCLUDE}", "-o", str(so), str(HERE / f"{source}.c"), "-lm"],
                   check=True)
    md = model_description if model_description is not None else \
        (HERE / f"{name}.xml").read_text()
    fmu = out_dir / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as zf:
        zf.writestr("modelDescription.xml", md)
        zf.write(so, f"binaries/linux64/{ident}.so")
    return fmu


def single_ssp(fmu: Path, instance: str, out: Path, connections=()) -> Path:
    """An SSP with the one component ``instance`` of ``fmu``."""
    from verifier.system.closed_loop import structure_from_fmus
    from verifier.system.ssp_write import write_ssp

    system = structure_from_fmus(instance.capitalize(), {instance: fmu}, list(connections))
    return write_ssp(system, Path(out))
