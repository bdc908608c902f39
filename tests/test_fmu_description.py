"""The project's model-description reader against FMPy's, the independent reading: every
variable, unit, capability flag and initial unknown of the project's FMUs and of the test
FMUs written as other tools write them; and its refusals of broken descriptions."""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import fmpy
import pytest
from test_fmu_support import built_fmus

from verifier.errors import InputError, ToolError
from verifier.master.fmu import FMUInstance
from verifier.system.fmu_description import describe, parse_description
from verifier.system.variables import read_model_description, read_variables

HERE = Path(__file__).parent / "fmus"
FLAGS = ("modelIdentifier", "needsExecutionTool", "canHandleVariableCommunicationStepSize",
         "canInterpolateInputs", "maxOutputDerivativeOrder",
         "canBeInstantiatedOnlyOncePerProcess", "canGetAndSetFMUstate",
         "canSerializeFMUstate", "providesDirectionalDerivative")


def _number(x):
    return None if x in (None, "") else float(x)


def _fmpy_view(md) -> dict:
    """What the project reads, as FMPy reads it (declared types applied by hand here)."""
    def resolved(sv, key):
        own = getattr(sv, key, None)
        if own not in (None, ""):
            return own
        return getattr(sv.declaredType, key, None) if sv.declaredType is not None else None

    variables = []
    for sv in md.modelVariables:
        real = sv.type == "Real"
        variables.append((
            sv.name, sv.valueReference, sv.type, sv.causality, sv.variability, sv.initial,
            sv.start, sv.description,
            sv.declaredType.name if sv.declaredType is not None else None,
            resolved(sv, "unit") if real else None,
            resolved(sv, "displayUnit") if real else None,
            _number(resolved(sv, "min")), _number(resolved(sv, "max")),
            _number(resolved(sv, "nominal")) if real else None))
    units = {u.name: ((tuple(int(getattr(u.baseUnit, k) or 0) for k in
                             ("kg", "m", "s", "A", "K", "mol", "cd", "rad")),
                       float(u.baseUnit.factor), float(u.baseUnit.offset))
                      if u.baseUnit else (None, 1.0, 0.0))
             for u in md.unitDefinitions}
    return {"root": (md.fmiVersion, md.guid, md.modelName, md.generationTool),
            "cs": tuple(getattr(md.coSimulation, k) for k in FLAGS),
            "variables": variables, "units": units,
            "derivatives": [u.variable.name for u in md.derivatives],
            "initial": [(u.variable.name, None if u.dependencies is None
                         else [d.name for d in u.dependencies]) for u in md.initialUnknowns]}


def _own_view(md) -> dict:
    variables = [(v.name, v.valueReference, v.type, v.causality, v.variability, v.initial,
                  v.start, v.description, v.declared_type, v.unit, v.display_unit, v.min,
                  v.max, v.nominal) for v in md.modelVariables]
    return {"root": (md.fmiVersion, md.guid, md.modelName, md.generationTool),
            "cs": tuple(getattr(md.coSimulation, k) for k in FLAGS),
            "variables": variables,
            "units": {n: (u.exponents, u.factor, u.offset) for n, u in md.units.items()},
            "derivatives": [u.variable.name for u in md.derivatives],
            "initial": [(u.variable.name, None if u.dependencies is None
                         else [d.name for d in u.dependencies]) for u in md.initialUnknowns]}


@pytest.mark.parametrize("name", ["Plant", "Sensors", "Controller", "Scenario", "PlantHiFi"])
def test_the_projects_fmus_read_as_fmpy_reads_them(name):
    fmu = built_fmus()[0][name]
    ours = describe(fmu)
    assert _own_view(ours) == _fmpy_view(fmpy.read_model_description(str(fmu)))
    assert ours.platforms == {"linux64"}
    # a variable's unit definition is the model's definition of its unit
    assert all(v.unit_definition is ours.units.get(v.unit) for v in ours.modelVariables
               if v.unit)


@pytest.mark.parametrize("xml", ["ball.xml", "stair.xml", "vdp.xml"])
def test_descriptions_written_as_other_tools_write_them(xml, tmp_path):
    text = (HERE / xml).read_bytes()
    fmu = tmp_path / "t.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", text)
    assert _own_view(parse_description(text)) == \
        _fmpy_view(fmpy.read_model_description(str(fmu), validate=False))


def test_one_cache_by_content_for_the_master_and_the_catalogue(tmp_path):
    fmu = built_fmus()[0]["Sensors"]
    copy = tmp_path / "elsewhere.fmu"
    copy.write_bytes(fmu.read_bytes())
    assert describe(copy) is describe(fmu)     # same bytes, one description
    assert FMUInstance("s", copy).variables is describe(fmu).variables
    assert read_variables(copy) == describe(fmu).variables


def _broken(tmp_path, text: str | None, members=()) -> Path:
    fmu = tmp_path / "broken.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        if text is not None:
            z.writestr("modelDescription.xml", text)
        for name in members:
            z.writestr(name, b"x")
    return fmu


BALL = (HERE / "ball.xml").read_text()


@pytest.mark.parametrize("text, fragment", [
    (None, "no item named 'modelDescription.xml'"),
    ("<fmiModelDescription fmiVersion='2.0'", "malformed XML"),
    (BALL.replace('declaredType="Velocity" start="0"', 'declaredType="Speed" start="0"'),
     "declaredType='Speed', which is not defined"),
    (BALL.replace('name="g" valueReference="2" causality="parameter" variability="fixed" '
                  'initial="exact"', 'name="g" valueReference="2" causality="input" '
                  'variability="fixed"'), "illegal combination of causality='input'"),
    (BALL.replace('<Unknown index="3"/>', '<Unknown index="30"/>'), "no variable of index"),
])
def test_a_broken_description_is_refused_naming_the_component(tmp_path, text, fragment):
    fmu = _broken(tmp_path, text, ["binaries/linux64/Ball.so"])
    with pytest.raises(InputError, match="component 'ball': cannot read broken.fmu: .*"
                       + fragment.replace("(", r"\(").replace(")", r"\)")):
        FMUInstance("ball", fmu)
    with pytest.raises(ToolError, match="the model description of .*broken.fmu cannot be read"):
        read_model_description(fmu)


def test_no_binary_for_this_platform_and_other_fmi_versions(tmp_path):
    with pytest.raises(InputError, match="has no binary for linux64"):
        FMUInstance("ball", _broken(tmp_path, BALL, ["binaries/win64/Ball.dll"]))
    three = BALL.replace('fmiVersion="2.0"', 'fmiVersion="3.0"')
    with pytest.raises(InputError, match="is FMI 3.0; only FMI 2.0"):
        FMUInstance("ball", _broken(tmp_path, three, ["binaries/linux64/Ball.so"]))


def test_an_fmu_member_outside_its_folder_is_not_unpacked(tmp_path):
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("modelDescription.xml", BALL)
        z.writestr("binaries/linux64/Ball.so", b"x")
        z.writestr("../escaped.txt", b"x")
    fmu = tmp_path / "evil.fmu"
    fmu.write_bytes(buf.getvalue())
    inst = FMUInstance("ball", fmu, unzip_dir=tmp_path / "unzip")
    with pytest.raises(ToolError, match="component 'ball': cannot load evil.fmu: member "
                                        "'../escaped.txt' lies outside the FMU"):
        inst.load()
    assert not (tmp_path / "escaped.txt").exists()
