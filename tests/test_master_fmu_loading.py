"""The master's use of what it reads and loads: a connection of a relative quantity takes no
unit offset (FMI 2.0: ``relativeQuantity="true"`` - "the offset of BaseUnit and
DisplayUnit must be ignored", 10 degC of it is 10 K), a library missing a required function
is closed again, and a log records the version of the library that compresses its chunks."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from importlib import metadata
from pathlib import Path

import fmpy
import pytest
from test_master_toyfmu import build_toy_fmu

from verifier.master import simulate
from verifier.master.fmi2_library import Fmi2Library
from verifier.scenario import Scenario
from verifier.system.fmu_description import parse_description

UNITS = ('<Unit name="1"><BaseUnit/></Unit>',
         '<Unit name="1"><BaseUnit/></Unit>\n  <Unit name="degC"><BaseUnit K="1" '
         'offset="273.15"/></Unit>\n  <Unit name="K"><BaseUnit K="1"/></Unit>')
DIFFERENCE = ('<TypeDefinitions><SimpleType name="TemperatureDifference"><Real unit="degC" '
              'relativeQuantity="true"/></SimpleType></TypeDefinitions>\n <DefaultExperiment')
#: how the source's output y (in degC) says it is a difference, or does not
MARKS = {
    "absolute": lambda text: text,
    "own": lambda text: text.replace('<Real unit="degC"/>',
                                     '<Real unit="degC" relativeQuantity="true"/>'),
    "declared type": lambda text: text.replace(" <DefaultExperiment", DIFFERENCE).replace(
        '<Real unit="degC"/>', '<Real declaredType="TemperatureDifference"/>'),
}


def _edited(fmu: Path, edit) -> Path:
    """``fmu`` rewritten with its modelDescription.xml passed through ``edit``."""
    with zipfile.ZipFile(fmu) as z:
        members = {n: z.read(n) for n in z.namelist()}
    text = members["modelDescription.xml"].decode()
    new = edit(text)
    assert new != text or edit is MARKS["absolute"]
    members["modelDescription.xml"] = new.encode()
    with zipfile.ZipFile(fmu, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    return fmu


@pytest.mark.parametrize("mark, expected", [("absolute", 10.0 + 273.15), ("own", 10.0),
                                            ("declared type", 10.0)])
def test_a_relative_quantity_is_connected_without_the_unit_offset(tmp_path, mark, expected):
    from verifier.system.closed_loop import add_parameters, structure_from_fmus
    from verifier.system.ssp_write import write_ssp

    src = build_toy_fmu(tmp_path, "T_src", "integrator", unit="degC")   # y = x0, held
    dst = build_toy_fmu(tmp_path, "T_dst", "sampled", unit="K")         # y = k u
    _edited(src, lambda text: MARKS[mark](text.replace(*UNITS)))
    _edited(dst, lambda text: text.replace(*UNITS))
    with zipfile.ZipFile(src) as z:
        ours = parse_description(z.read("modelDescription.xml")).variables["y"]
    assert ours.relative_quantity == (mark != "absolute")
    if mark == "declared type":
        # FMPy reads a type's relativeQuantity (not a variable's own: fmpy 0.3.32's
        # ``"relativeQuantity" in value`` asks the element for a child of that name)
        sv = {v.name: v for v in fmpy.read_model_description(str(src)).modelVariables}["y"]
        assert sv.declaredType.relativeQuantity is True
    system = structure_from_fmus("Temperatures", {"src": src, "dst": dst},
                                 [("src", "y", "dst", "u")])
    add_parameters(system, {"src.x0": 10.0})
    ssp = write_ssp(system, tmp_path / "t.ssp")
    r = simulate(Scenario(duration=0.003, step=0.001), ssp=ssp)
    assert r["dst.u"].values == pytest.approx([expected] * 4, rel=0, abs=1e-9)


def _maps() -> str:
    return Path("/proc/self/maps").read_text()


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc (Linux)")
def test_a_library_missing_a_required_function_is_closed(tmp_path):
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    folder = tmp_path / "partial"
    lib_dir = folder / "binaries" / "linux64"
    lib_dir.mkdir(parents=True)
    (tmp_path / "p.c").write_text("void *fmi2Instantiate(void) { return 0; }\n")
    so = lib_dir / "Partial.so"
    subprocess.run([cc, "-shared", "-fPIC", "-o", str(so), str(tmp_path / "p.c")], check=True)
    with pytest.raises(LookupError, match="the library exports no fmi2FreeInstance"):
        Fmi2Library(folder, "Partial")
    # dlclose unmapped it: nothing in the process holds the library any more
    assert str(so) not in _maps()


def test_a_log_records_the_version_of_its_chunk_compression(tmp_path):
    from test_master_toyfmu import toy_ssp
    from verifier.log import read_log

    ssp = toy_ssp(tmp_path, {"plant": "integrator", "ctrl": "sampled"},
                  [("plant", "y", "ctrl", "u"), ("ctrl", "y", "plant", "u")])
    log = tmp_path / "run.mcap"
    simulate(Scenario(duration=0.002, step=0.001), ssp=ssp, log=log)
    with open(log, "rb") as f:       # the chunks are lz4's (MCAP chunk record, opcode 6)
        assert b"lz4" in f.read()
    versions = read_log(log).metadata["versions"]
    assert versions["lz4"] == metadata.version("lz4")
    assert "zstandard" not in versions     # no run compresses with it
