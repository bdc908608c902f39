"""SSP 1.0 writer and reader: schema-valid output with the literal prefixes, any valid SSP
read (not only ours), malformed or unsupported input refused naming the element and line."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from test_master_toyfmu import build_toy_fmu, project_fmus
from verifier.errors import InputError
from verifier.master import export_ssp, simulate
from verifier.scenario import Scenario, scenario_from_text
from verifier.system import CONNECTIONS, read_ssp

SCHEMA_DIR = Path(__import__("fmpy").__file__).parent / "ssp" / "schema"


def _schema(name: str) -> etree.XMLSchema:
    return etree.XMLSchema(etree.parse(str(SCHEMA_DIR / name)))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("ssp")
    scen = scenario_from_text("scenario:\n  duration: 3 s\n  seed: 5\n  setpoint: {kind: table, "
                              "points: [[0 s, 0 m], [1 s, 10 cm]]}\n  parameters:\n"
                              "    controller.full_state: true\n")
    return export_ssp(project_fmus(), out / "BalancingRobot.ssp", scenario=scen)


def test_export_is_schema_valid_with_standard_prefixes(exported):
    with zipfile.ZipFile(exported) as zf:
        names = zf.namelist()
        ssd = zf.read("SystemStructure.ssd")
        ssvs = {n: zf.read(n) for n in names if n.endswith(".ssv")}
    assert names[0] == "SystemStructure.ssd"
    assert {n for n in names if n.endswith(".fmu")} == {
        "resources/Plant.fmu", "resources/Sensors.fmu", "resources/Controller.fmu",
        "resources/Scenario.fmu"}
    _schema("SystemStructureDescription.xsd").assertValid(etree.fromstring(ssd))
    ssv_schema = _schema("SystemStructureParameterValues.xsd")
    for data in ssvs.values():
        ssv_schema.assertValid(etree.fromstring(data))
    text = ssd.decode()
    for literal in ("<ssd:SystemStructureDescription", "<ssd:Connection ", "<ssc:Real",
                    "<ssc:Integer", "<ssd:ParameterBinding", 'version="1.0"'):
        assert literal in text
    assert b"<ssv:ParameterSet" in ssvs["resources/scenario.ssv"]


def test_export_reads_back_and_is_deterministic(exported, tmp_path):
    system = read_ssp(exported, tmp_path / "x")
    assert list(system.components) == ["scenario", "plant", "sensors", "controller"]
    assert [(c.start_element, c.start_connector, c.end_element, c.end_connector)
            for c in system.connections] == list(CONNECTIONS)
    assert system.components["plant"].connectors["torque_cmd"].unit == "N.m"
    assert system.components["sensors"].connectors["encoder_counts"].type == "Integer"
    p = system.components["scenario"].parameters
    assert p["setpoint_kind"].value == 4 and p["table_n"].value == 2
    assert p["table_x_2"].value == pytest.approx(0.1) and p["table_x_2"].unit == "m"
    assert system.components["controller"].parameters["full_state"].value is True
    assert system.components["sensors"].parameters["seed"].value == 5
    assert system.stop_time == 3.0 and system.units["N.m"].exponents == {"kg": 1, "m": 2,
                                                                         "s": -2}
    again = export_ssp(project_fmus(), tmp_path / "again.ssp", scenario=scenario_from_text(
        "scenario:\n  duration: 3 s\n  seed: 5\n  setpoint: {kind: table, "
        "points: [[0 s, 0 m], [1 s, 10 cm]]}\n  parameters:\n"
        "    controller.full_state: true\n"))
    assert again.read_bytes() == exported.read_bytes()


def test_fmpy_reads_the_export(exported):
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(exported))  # validates against the schema as well
    assert {c.name for c in ssd.system.elements} == {"scenario", "plant", "sensors",
                                                    "controller"}
    assert len(ssd.system.connections) == len(CONNECTIONS)


def test_the_master_runs_the_parameters_of_the_package(exported):
    r = simulate(None, ssp=exported, duration=2.0)
    # the table setpoint (0 -> 10 cm over 1 s, held) comes from the SSV values
    np.testing.assert_allclose(r["scenario.x_ref"].values[[0, 500, 1000, 2000]],
                               [0.0, 0.05, 0.1, 0.1], atol=1e-12)


# -- a hand-written SSP in another style ---------------------------------------------------

FOREIGN = """<?xml version="1.0" encoding="UTF-8"?>
<SystemStructureDescription xmlns="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:c="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:v="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="Foreign">
  <System name="Top">
    <Connectors>
      <Connector name="monitor" kind="output"><c:Real/></Connector>
    </Connectors>
    <ParameterBindings>
      <ParameterBinding source="params.ssv"/>
    </ParameterBindings>
    <Elements>
      <Component name="src" source="src.fmu">
        <Connectors>
          <Connector name="y" kind="output"/>
        </Connectors>
        <ParameterBindings>
          <ParameterBinding prefix="src.">
            <ParameterValues>
              <v:ParameterSet version="1.0" name="inline">
                <v:Parameters>
                  <v:Parameter name="src.x0"><v:Real value="2" unit="m"/></v:Parameter>
                  <v:Parameter name="other.x0"><v:Real value="7"/></v:Parameter>
                </v:Parameters>
              </v:ParameterSet>
            </ParameterValues>
          </ParameterBinding>
        </ParameterBindings>
      </Component>
      <Component name="dst" source="./dst.fmu" implementation="CoSimulation">
        <Connectors>
          <Connector name="u" kind="input"><c:Real unit="m"/></Connector>
        </Connectors>
      </Component>
    </Elements>
    <Connections>
      <!-- y is in m, u in m: the transformation scales and shifts -->
      <Connection startElement="src" startConnector="y" endElement="dst" endConnector="u">
        <c:LinearTransformation factor="3" offset="0.5"/>
      </Connection>
      <Connection startElement="src" startConnector="y" endConnector="monitor"/>
    </Connections>
  </System>
  <DefaultExperiment startTime="0" stopTime="0.05"/>
</SystemStructureDescription>
"""

PARAMS = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="system">
  <ssv:Parameters>
    <ssv:Parameter name="dst.k"><ssv:Real value="-1"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""


@pytest.fixture(scope="module")
def toys(tmp_path_factory):
    out = tmp_path_factory.mktemp("toys")
    return {"src": build_toy_fmu(out, "Src", "integrator"),
            "dst": build_toy_fmu(out, "Dst", "sampled")}


def _package(path: Path, ssd: str, toys, extra=None) -> Path:
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        zf.write(toys["src"], "src.fmu")
        zf.write(toys["dst"], "dst.fmu")
        for name, text in (extra or {}).items():
            zf.writestr(name, text)
    return path


def test_reads_a_foreign_ssp_with_default_namespace(toys, tmp_path):
    schema = _schema("SystemStructureDescription.xsd")
    schema.assertValid(etree.fromstring(FOREIGN.encode()))
    ssp = _package(tmp_path / "foreign.ssp", FOREIGN, toys, {"params.ssv": PARAMS})
    system = read_ssp(ssp, tmp_path / "x")
    assert system.name == "Top" and system.stop_time == 0.05
    assert system.components["src"].parameters["x0"].value == 2.0
    assert "x0" not in system.components["dst"].parameters
    assert system.components["dst"].parameters["k"].value == -1.0
    assert len(system.connections) == 1 and system.connections[0].factor == 3.0
    assert any("system connector" in w for w in system.warnings)
    r = simulate(None, ssp=ssp, scheme="jacobi")
    assert r.end_time == pytest.approx(0.05)  # the DefaultExperiment
    # y = x0 = 2 (u unconnected, held at 0); u = 3 y + 0.5; dst.y = k u sampled
    np.testing.assert_allclose(r["src.y"].values, 2.0)
    np.testing.assert_allclose(r["dst.u"].values, 6.5)
    np.testing.assert_allclose(r["dst.y"].values, -6.5)


def test_reads_an_unzipped_package_directory(toys, tmp_path):
    d = tmp_path / "pkg"
    d.mkdir()
    (d / "SystemStructure.ssd").write_text(FOREIGN)
    (d / "params.ssv").write_text(PARAMS)
    for name, path in toys.items():
        (d / f"{name}.fmu").write_bytes(path.read_bytes())
    system = read_ssp(d)
    assert system.components["dst"].fmu_path == d / "dst.fmu"


def _replace(old: str, new: str) -> str:
    assert old in FOREIGN, old
    return FOREIGN.replace(old, new)


# (SSD text, text on the line the error must point at, message)
MALFORMED = [
    (_replace('version="1.0" name="Foreign"', 'version="2.0" name="Foreign"'),
     'version="2.0"', "unsupported SSP version '2.0'"),
    (_replace("</Elements>", '<System name="inner"/></Elements>'), '<System name="inner"/>',
     "nested systems"),
    (_replace('source="./dst.fmu"', 'source="missing.fmu"'), 'source="missing.fmu"',
     "not a file inside"),
    (_replace('<Component name="src" source="src.fmu">',
              '<Component name="src" source="src.fmu" type="application/x-ssp-package">'),
     'type="application/x-ssp-package"', "component type"),
    (_replace('implementation="CoSimulation"', 'implementation="ModelExchange"'),
     'implementation="ModelExchange"', "co-simulation only"),
    (_replace('endElement="dst" endConnector="u">', 'endElement="dts" endConnector="u">'),
     'endElement="dts"', "did you mean 'dst'"),
    (_replace('factor="3"', 'factor="three"'), 'factor="three"', "is not a number"),
    (_replace('<c:LinearTransformation factor="3" offset="0.5"/>',
              '<c:BooleanMappingTransformation/>'), 'endElement="dst" endConnector="u"',
     "BooleanMappingTransformation"),
    (_replace('kind="input"', 'kind="sideways"'), 'kind="sideways"', "kind='sideways'"),
    (_replace('<v:Real value="2" unit="m"/>', '<v:String value="two"/>'), '<v:String',
     "String parameters are not supported"),
    (_replace("</ParameterValues>", '</ParameterValues><ParameterMapping source="m.ssm"/>'),
     "<ParameterMapping", "parameter mappings"),
    (_replace('<v:Real value="2" unit="m"/>', '<v:Real value="2.x"/>'), 'value="2.x"',
     "not a valid Real"),
    (_replace('<Connector name="y" kind="output"/>',
              '<Connector name="y" kind="output"/><Connector name="y" kind="output"/>'),
     '<Connector name="y" kind="output"/><Connector', "duplicate connector"),
    (_replace("</Connections>\n  </System>", "</Connections>\n  <SignalDictionaries/></System>"),
     "<SignalDictionaries/>", "signal dictionaries"),
    (FOREIGN.replace("</Connections>", "</Connection>"), None, "malformed XML"),
    (FOREIGN.replace("SystemStructureDescription xmlns=", "SystemDescription xmlns=")
     .replace("</SystemStructureDescription>", "</SystemDescription>"), 'name="Foreign">',
     "root element must be ssd:SystemStructureDescription"),
]


@pytest.mark.parametrize("ssd, marker, needle", MALFORMED)
def test_malformed_ssd_names_element_and_line(toys, tmp_path, ssd, marker, needle):
    ssp = _package(tmp_path / "bad.ssp", ssd, toys, {"params.ssv": PARAMS})
    with pytest.raises(InputError) as exc:
        read_ssp(ssp, tmp_path / "x")
    assert needle in str(exc.value)
    assert exc.value.file.endswith("SystemStructure.ssd")
    if marker is not None:
        lines = [i for i, text in enumerate(ssd.splitlines(), start=1) if marker in text]
        assert exc.value.line == lines[0]


def test_bad_package_files(toys, tmp_path):
    (tmp_path / "notzip.ssp").write_text("hello")
    with pytest.raises(InputError, match="not an SSP package"):
        read_ssp(tmp_path / "notzip.ssp")
    with zipfile.ZipFile(tmp_path / "empty.ssp", "w") as zf:
        zf.writestr("readme.txt", "x")
    with pytest.raises(InputError, match="no SystemStructure.ssd"):
        read_ssp(tmp_path / "empty.ssp")
    with pytest.raises(InputError, match="no such SSP"):
        read_ssp(tmp_path / "nothere.ssp")
    bad_ssv = _package(tmp_path / "badssv.ssp", FOREIGN, toys, {"params.ssv": "<oops"})
    with pytest.raises(InputError) as exc:
        read_ssp(bad_ssv, tmp_path / "x")
    assert exc.value.file.endswith("params.ssv") and "malformed XML" in str(exc.value)


@pytest.mark.parametrize("old, new, needle", [
    ('startConnector="y" endElement="dst"', 'startConnector="yy" endElement="dst"',
     "has no variable 'yy' (did you mean 'y'?)"),
    ('endConnector="u">', 'endConnector="steps">', "not an input"),
    ('<Connector name="u" kind="input"><c:Real unit="m"/>',
     '<Connector name="u" kind="input"><c:Integer/>', "type Integer but the FMU variable"),
    ('<Connector name="y" kind="output"/>', '<Connector name="yy" kind="output"/>',
     "has no such variable"),
])
def test_connections_are_checked_against_the_fmus(toys, tmp_path, old, new, needle):
    ssp = _package(tmp_path / "bad.ssp", _replace(old, new), toys, {"params.ssv": PARAMS})
    log = tmp_path / "never.mcap"
    with pytest.raises(InputError, match=needle.replace("(", r"\(").replace(")", r"\)").replace(
            "?", r"\?")) as exc:
        simulate(Scenario(duration=0.01), ssp=ssp, log=log)
    assert exc.value.file.endswith("SystemStructure.ssd") and exc.value.line
    assert not log.exists()


def test_type_and_unit_mismatch_across_a_connection(tmp_path):
    out = tmp_path
    a = build_toy_fmu(out, "A", "integrator")
    s_fmu = build_toy_fmu(out, "S", "sampled", unit="s")
    ssd = FOREIGN.replace('startConnector="y" endElement="dst" endConnector="u"',
                          'startConnector="steps" endElement="dst" endConnector="u"') \
        .replace('<Connector name="u" kind="input"><c:Real unit="m"/>',
                 '<Connector name="u" kind="input"><c:Real unit="s"/>')
    ssp = _package(tmp_path / "type.ssp", ssd, {"src": a, "dst": s_fmu}, {"params.ssv": PARAMS})
    with pytest.raises(InputError, match="type mismatch: src.steps is Integer, dst.u is Real"):
        simulate(Scenario(duration=0.01), ssp=ssp)
    ssd = FOREIGN.replace('<Connector name="u" kind="input"><c:Real unit="m"/>',
                          '<Connector name="u" kind="input"><c:Real unit="s"/>')
    ssp = _package(tmp_path / "unit.ssp", ssd, {"src": a, "dst": s_fmu}, {"params.ssv": PARAMS})
    with pytest.raises(InputError, match="unit mismatch: m -> s"):
        simulate(Scenario(duration=0.01), ssp=ssp)
