"""What FMI 2.0 requires of a ``modelDescription.xml`` is refused when it is missing or
malformed, naming the FMU file, the element, its line and the attribute (never an internal
error, an empty description or a silently dropped bound): the required attributes of the
standard's schema (fmi2ModelDescription.xsd: ``fmiVersion``, ``guid``; ``modelIdentifier``
of ``CoSimulation``), the schema types of the numbers (fmi2ScalarVariable.xsd and
fmi2AttributeGroups.xsd: Real ``min``/``max``/``nominal``/``start`` are ``xs:double``,
Integer and Enumeration ones ``xs:int``, a Boolean ``start`` ``xs:boolean``, as XML Schema
part 2 writes them; fmi2Unit.xsd: a ``BaseUnit``'s exponents ``xs:int``, its ``factor`` and
``offset`` ``xs:double``; ``maxOutputDerivativeOrder`` ``xs:unsignedInt``), unique variable names (section 2.2.7) and other FMI versions. What the
schema allows is read as FMPy reads it."""

from __future__ import annotations

import subprocess
import sys
import zipfile

import fmpy
import pytest
from test_fmu_description import BALL, _broken, _fmpy_view, _own_view

from verifier.errors import InputError, ToolError
from verifier.master.fmu import FMUInstance
from verifier.system.fmu_description import DescriptionError, parse_description
from verifier.system.variables import read_variables

GUID = 'guid="{5c7a3a2e-0b0e-4b8e-9d49-8a9d7c6b0001}"'


def _line_of(text: str, fragment: str) -> int:
    """The 1-based line of ``text`` on which ``fragment`` stands (counted here, by hand)."""
    [line] = [i for i, row in enumerate(text.splitlines(), 1) if fragment in row]
    return line


@pytest.mark.parametrize("drop, element, attribute", [
    (" " + GUID, "fmiModelDescription", "guid"),
    (' fmiVersion="2.0"', "fmiModelDescription", "fmiVersion"),
    (' modelIdentifier="Ball"', "CoSimulation", "modelIdentifier"),
])
def test_a_missing_required_attribute_names_element_line_and_attribute(
        tmp_path, drop, element, attribute):
    text = BALL.replace(drop, "")
    assert text != BALL
    line = _line_of(text, f"<{element}")
    fmu = _broken(tmp_path, text, ["binaries/linux64/Ball.so"])
    with pytest.raises(InputError) as info:
        FMUInstance("ball", fmu)
    assert f"cannot read broken.fmu: <{element}> (line {line}) has no {attribute} " \
           "attribute" in str(info.value)
    with pytest.raises(ToolError, match=f"broken.fmu cannot be read: <{element}> "
                                        fr"\(line {line}\) has no {attribute}"):
        read_variables(fmu)


def test_a_variable_without_a_value_reference_is_named():
    message, line = _refusal('name="e" valueReference="3"', 'name="e"')
    assert message == (f"variable 'e' (line {line}) has no valueReference attribute, which "
                       "FMI 2.0 requires")


@pytest.fixture(scope="module")
def loop_ssp(tmp_path_factory):
    from test_master_toyfmu import toy_ssp
    return toy_ssp(tmp_path_factory.mktemp("md"), {"plant": "integrator", "ctrl": "sampled"},
                   [("plant", "y", "ctrl", "u"), ("ctrl", "y", "plant", "u")])


def _with_description(ssp, out, edit):
    """A copy of SSP ``ssp`` at ``out`` whose plant FMU's modelDescription is ``edit(text)``."""
    with zipfile.ZipFile(ssp) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename.endswith("T_plant.fmu"):
                fmu = out.parent / "T_plant.fmu"
                fmu.write_bytes(data)
                doctored = out.parent / "doctored.fmu"
                with zipfile.ZipFile(fmu) as f, zipfile.ZipFile(doctored, "w") as g:
                    for member in f.infolist():
                        body = f.read(member)
                        if member.filename == "modelDescription.xml":
                            body = edit(body.decode()).encode()
                        g.writestr(member, body)
                data = doctored.read_bytes()
            dst.writestr(item, data)
    return out


@pytest.mark.parametrize("pattern, element, attribute", [
    (r' guid="\{[^}]*\}"', "fmiModelDescription", "guid"),
    (r' fmiVersion="2.0"', "fmiModelDescription", "fmiVersion"),
    (r' modelIdentifier="T_plant"', "CoSimulation", "modelIdentifier"),
])
def test_the_cli_refuses_it_in_one_line(loop_ssp, tmp_path, pattern, element, attribute):
    import re
    bad = _with_description(loop_ssp, tmp_path / "bad.ssp",
                            lambda text: re.sub(pattern, "", text, count=1))
    scen = tmp_path / "s.yaml"
    scen.write_text("scenario:\n  duration: 0.01 s\n")
    cp = subprocess.run([sys.executable, "-m", "verifier.cli", "simulate", str(scen), "--ssp",
                         str(bad), "--no-log"], cwd=tmp_path, capture_output=True, text=True,
                        timeout=300)
    assert cp.returncode == 2, cp.stderr     # bad input (the CLI's code for it)
    assert "Traceback" not in cp.stderr and "internal error" not in cp.stderr, cp.stderr
    assert cp.stderr.count("\n") == 1, cp.stderr
    assert "T_plant.fmu" in cp.stderr
    assert f"<{element}> (line " in cp.stderr and f"has no {attribute} attribute" in cp.stderr


# (replace, by, the variable or type named, the attribute, the value refused)
BAD_NUMBERS = [
    ('<Real min="0.5" max="1" start="0.7"/>', '<Real min="abc" max="1" start="0.7"/>',
     "e", "min", "abc"),
    ('<Real min="0.5" max="1" start="0.7"/>', '<Real min="0.5" max="1,5" start="0.7"/>',
     "e", "max", "1,5"),
    ('<Real min="0.5" max="1" start="0.7"/>', '<Real min="0.5" max="1" start="0.7"'
     ' nominal="1_0"/>', "e", "nominal", "1_0"),
    # Python's float() takes these; xs:double does not (its special values are INF, NaN)
    ('<Real min="0.5" max="1" start="0.7"/>', '<Real min="0.5" max="1" start="inf"/>',
     "e", "start", "inf"),
    ('<Real min="0.5" max="1" start="0.7"/>', '<Real min="0.5" max="1" start="infinity"/>',
     "e", "start", "infinity"),
    # and digits of other scripts (ARABIC-INDIC DIGIT SEVEN: float() reads it as 7)
    ('<Real min="0.5" max="1" start="0.7"/>', '<Real min="0.5" max="1" start="0.\u0667"/>',
     "e", "start", "0.\u0667"),
    ('<Real declaredType="Acceleration" start="-9.81"/>',
     '<Real declaredType="Acceleration" start=""/>', "g", "start", ""),
]


@pytest.mark.parametrize("old, new, name, key, value", BAD_NUMBERS)
def test_a_real_that_is_not_an_xs_double_is_refused(tmp_path, old, new, name, key, value):
    text = BALL.replace(old, new)
    assert text != BALL
    line = _line_of(text, f'name="{name}"')
    with pytest.raises(DescriptionError) as info:
        parse_description(text.encode())
    assert str(info.value) == f"variable '{name}' (line {line}): {key}={value!r} is not a " \
                              "number (xs:double)"
    fmu = _broken(tmp_path, text, ["binaries/linux64/Ball.so"])
    with pytest.raises(InputError, match="cannot read broken.fmu: variable"):
        FMUInstance("ball", fmu)


def test_a_declared_types_bad_bound_names_the_type_element():
    text = BALL.replace('unit="m" min="-10"', 'unit="m" min="-1O"')
    line = _line_of(text, 'SimpleType name="Position"')
    with pytest.raises(DescriptionError, match=f"variable 'h' \\(its declared type's <Real>, "
                                               f"line {line}\\): min='-1O' is not a number"):
        parse_description(text.encode())


# an Integer, an Enumeration and a Boolean next to BALL's Real variables
TYPED = BALL.replace(
    " </TypeDefinitions>",
    '  <SimpleType name="Mode"><Enumeration><Item name="a" value="1"/><Item name="b" '
    'value="2"/></Enumeration></SimpleType>\n </TypeDefinitions>').replace(
    " </ModelVariables>",
    '  <ScalarVariable name="n" valueReference="6" causality="parameter" variability="fixed">'
    '<Integer min="0" max="10" start="3"/></ScalarVariable>\n'
    '  <ScalarVariable name="mode" valueReference="7" causality="parameter" '
    'variability="fixed"><Enumeration declaredType="Mode" min="1" max="2" start="1"/>'
    '</ScalarVariable>\n'
    '  <ScalarVariable name="on" valueReference="8" causality="parameter" variability="fixed">'
    '<Boolean start="true"/></ScalarVariable>\n </ModelVariables>')


@pytest.mark.parametrize("old, new, name, message", [
    ('<Integer min="0"', '<Integer min="abc"', "n", "min='abc' is not a 32-bit integer"),
    ('<Integer min="0"', '<Integer min="0.5"', "n", "min='0.5' is not a 32-bit integer"),
    ('max="10" start="3"', 'max="10" start="3e0"', "n", "start='3e0' is not a 32-bit"),
    ('<Integer min="0"', '<Integer min="-2147483649"', "n", "min='-2147483649' is not a 32"),
    ('max="2" start="1"', 'max="2" start="one"', "mode", "start='one' is not a 32-bit"),
    ('<Boolean start="true"/>', '<Boolean start="yes"/>', "on",
     "start='yes' is not a boolean"),
    ('<Boolean start="true"/>', '<Boolean start="True"/>', "on",
     "start='True' is not a boolean"),
    ('max="10" start="3"', 'max="10" start="\u0663"', "n", "start='\u0663' is not a 32-bit"),
    ('<Real min="0.5" max="1"', '<Real relativeQuantity="yes" min="0.5" max="1"', "e",
     "relativeQuantity='yes' is not a boolean (true, false, 1 or 0)"),
])
def test_integers_enumerations_and_booleans_of_the_wrong_form(old, new, name, message):
    parse_description(TYPED.encode())     # the unchanged text reads
    text = TYPED.replace(old, new)
    assert text != TYPED
    line = _line_of(text, f'name="{name}"')
    with pytest.raises(DescriptionError) as info:
        parse_description(text.encode())
    assert str(info.value).startswith(f"variable '{name}' (line {line}): {message}")


@pytest.mark.parametrize("old, new", [
    ('min="0.5" max="1" start="0.7"', 'min="-INF" max="INF" start=" 7E-1 "'),
    ('min="0.5" max="1" start="0.7"', 'min=".5" max="1." start="NaN"'),
    ('min="0.5" max="1" start="0.7"', 'min="+0.5" max="1e0" start="0.7"'),
    ('<Integer min="0" max="10" start="3"/>', '<Integer min="-2147483648" max="+2147483647" '
     'start="03"/>'),
    ('<Boolean start="true"/>', '<Boolean start="0"/>'),
    ('<Boolean start="true"/>', '<Boolean start="false"/>'),
])
def test_what_the_schema_allows_reads_as_fmpy_reads_it(tmp_path, old, new):
    text = TYPED.replace(old, new)
    assert text != TYPED
    fmu = _broken(tmp_path, text)
    ours = _own_view(parse_description(text.encode()))
    theirs = _fmpy_view(fmpy.read_model_description(str(fmu), validate=False))
    assert repr(ours) == repr(theirs)   # repr: NaN equals NaN


@pytest.mark.parametrize("version", ["1.0", "3.0"])
def test_other_fmi_versions_are_refused_by_the_reader(tmp_path, version):
    text = BALL.replace('fmiVersion="2.0"', f'fmiVersion="{version}"')
    fmu = _broken(tmp_path, text, ["binaries/linux64/Ball.so"])
    with pytest.raises(ToolError) as info:
        read_variables(fmu)      # was: an empty dict, without complaint
    assert str(info.value).endswith(
        f"broken.fmu cannot be read: <fmiModelDescription> (line 2): fmiVersion="
        f"'{version}': the FMU is FMI {version}; only FMI 2.0 is supported")


def test_a_duplicate_variable_name_is_refused_naming_both_lines():
    text = BALL.replace('name="v" valueReference="1"', 'name="h" valueReference="1"')
    first = _line_of(BALL, 'name="h"')
    second = _line_of(BALL, 'name="v"')
    with pytest.raises(DescriptionError) as info:
        parse_description(text.encode())
    assert str(info.value) == (f"variable 'h' (line {second}): the name is already that of "
                               f"the variable of line {first}")


@pytest.mark.parametrize("old, new, where, key, value, what", [
    # ARABIC-INDIC DIGIT ONE: int() reads it as 1; xs:int has ASCII digits only
    ('<BaseUnit m="1"/>', '<BaseUnit m="\u0661"/>', "<BaseUnit> ({}) of unit 'm'", "m", "\u0661",
     "an integer (xs:int)"),
    ('<BaseUnit m="1" s="-1"/>', '<BaseUnit m="1" s="-1_0"/>',
     "<BaseUnit> ({}) of unit 'm/s'", "s", "-1_0",
     "an integer (xs:int)"),
    ('<BaseUnit m="1" s="-2"/>', '<BaseUnit m="1" s="-2" factor="infinity"/>',
     "<BaseUnit> ({}) of unit 'm/s2'",
     "factor", "infinity", "a number (xs:double)"),
    ('<BaseUnit m="1"/>', '<BaseUnit m="1" offset="1e1_0"/>',
     "<BaseUnit> ({}) of unit 'm'", "offset", "1e1_0",
     "a number (xs:double)"),
    # an empty value is no number (only a missing one takes the default)
    ('<BaseUnit m="1"/>', '<BaseUnit m=""/>',
     "<BaseUnit> ({}) of unit 'm'", "m", "", "an integer (xs:int)"),
    ('<BaseUnit m="1"/>', '<BaseUnit m="2147483648"/>',
     "<BaseUnit> ({}) of unit 'm'", "m", "2147483648",
     "an integer (xs:int)"),
    # more digits than int() reads (4300): out of range, not an internal error
    ('<BaseUnit m="1"/>', f'<BaseUnit m="{"9" * 5000}"/>',
     "<BaseUnit> ({}) of unit 'm'", "m", "9" * 5000,
     "an integer (xs:int)"),
    # NO-BREAK SPACE: str.strip() removes it, XML's whitespace collapse does not
    ('<BaseUnit m="1"/>', '<BaseUnit m="1\u00a0"/>', "<BaseUnit> ({}) of unit 'm'", "m", "1\u00a0",
     "an integer (xs:int)"),
    ('valueReference="3"', 'valueReference="1_0"', "variable 'e' ({})", "valueReference", "1_0",
     "an unsigned integer (xs:unsignedInt)"),
    ('valueReference="3"', 'valueReference="-1"', "variable 'e' ({})", "valueReference", "-1",
     "an unsigned integer (xs:unsignedInt)"),
    # xs:unsignedInt: 0 to 4294967295
    ('<CoSimulation', '<CoSimulation maxOutputDerivativeOrder="4294967296"', "<CoSimulation> ({})",
     "maxOutputDerivativeOrder", "4294967296", "an unsigned integer (xs:unsignedInt)"),
    ('<CoSimulation', '<CoSimulation maxOutputDerivativeOrder="-1"', "<CoSimulation> ({})",
     "maxOutputDerivativeOrder", "-1", "an unsigned integer (xs:unsignedInt)"),
])
def test_a_bad_number_names_its_variable_or_unit_line_and_attribute(
        old, new, where, key, value, what):
    # a line alone is hard to find in a generated description: the variable's or unit's
    # name comes with it
    message, line = _refusal(old, new)
    assert message == f"{where.format(f'line {line}')}: {key}={value!r} is not {what}"


def _refusal(old: str, new: str) -> tuple[str, int]:
    """(the reader's message, the line of ``new``) for the test FMU's description with its
    first ``old`` replaced by ``new``, which must be refused."""
    text = BALL.replace(old, new, 1)
    assert text != BALL
    with pytest.raises(DescriptionError) as info:
        parse_description(text.encode())
    return str(info.value), _line_of(text, new)


def test_a_units_and_capabilitys_numbers_in_the_schemas_forms_are_read():
    text = BALL.replace('<BaseUnit m="1" s="-2"/>',
                        '<BaseUnit m="+1" s=" -2 " factor="1.5E0" offset="-.25"/>')
    assert text != BALL
    text = text.replace('<CoSimulation', '<CoSimulation maxOutputDerivativeOrder="4294967295"')
    md = parse_description(text.encode())
    assert md.coSimulation.maxOutputDerivativeOrder == 4294967295
    unit = md.units["m/s2"]
    # kg m s A K mol cd rad: metre to the first, second to the minus second
    assert unit.exponents == (0, 1, -2, 0, 0, 0, 0, 0)
    assert (unit.factor, unit.offset) == (1.5, -0.25)


@pytest.mark.parametrize("old, new, message", [
    ('canHandleVariableCommunicationStepSize="true"',
     'canHandleVariableCommunicationStepSize="yes"',
     "<CoSimulation> (line {line}): canHandleVariableCommunicationStepSize='yes' is not a "
     "boolean (true, false, 1 or 0)"),
    ('<Unknown index="1"/>', '<Unknown index="\u0661"/>',
     "<Unknown> (line {line}): no variable of index '\u0661'"),
    ('<Unknown index="1"/>', '<Unknown index="0_1"/>',
     "<Unknown> (line {line}): no variable of index '0_1'"),
    # schema-valid doubles that convert nothing
    ('<BaseUnit m="1"/>', '<BaseUnit m="1" factor="0"/>',
     "<BaseUnit> (line {line}) of unit 'm': factor='0', offset=None is no conversion (a "
     "finite, non-zero factor and a finite offset)"),
    ('<BaseUnit m="1"/>', '<BaseUnit m="1" factor="NaN"/>',
     "<BaseUnit> (line {line}) of unit 'm': factor='NaN', offset=None is no conversion (a "
     "finite, non-zero factor and a finite offset)"),
    ('<BaseUnit m="1"/>', '<BaseUnit m="1" offset="-INF"/>',
     "<BaseUnit> (line {line}) of unit 'm': factor=None, offset='-INF' is no conversion (a "
     "finite, non-zero factor and a finite offset)"),
])
def test_a_flag_index_or_unit_conversion_that_is_no_such_thing_is_refused(old, new, message):
    got, line = _refusal(old, new)
    assert got == message.format(line=line)


def test_the_schemas_blanks_and_forms_are_read_where_pythons_differ():
    # XML's collapse removes tab, newline, carriage return and space at the ends; a
    # list (dependencies) is separated by them; the flag's xs:boolean forms
    text = BALL.replace('canHandleVariableCommunicationStepSize="true"',
                        'canHandleVariableCommunicationStepSize="\t1 "')
    text = text.replace('valueReference="3"', 'valueReference=" +03\t"')
    text = text.replace('<Unknown index="1"/>', '<Unknown index=" 1" dependencies="\t5\n 6 "/>')
    assert text.count("\t") == 3
    md = parse_description(text.encode())
    assert md.coSimulation.canHandleVariableCommunicationStepSize is True
    assert md.variables["e"].valueReference == 3
    first = md.outputs[0]
    assert first.variable.name == "h"
    assert [v.name for v in first.dependencies] == ["g", "e"]
