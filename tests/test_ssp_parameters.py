"""Every parameter value of the closed loop as SSV: ``closed_loop_parameters`` reads the
start values the FMUs were built with, ``export_ssp`` writes them as one ``resources/*.ssv``
per component bound on the component, and the master applies those bindings."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from test_master_toyfmu import project_fmus
from verifier.system import closed_loop_parameters, read_ssp
from verifier.system.closed_loop import export_ssp
from verifier.master import simulate
from verifier.scenario import scenario_from_text

SCHEMA_DIR = Path(__import__("fmpy").__file__).parent / "ssp" / "schema"
NS_SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
NS_SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
RUN = scenario_from_text("""scenario:
  duration: 1 s
  push: {time: 0.1 s, force: 3 N, duration: 0.1 s}
""")


def _md_parameters(fmu: Path) -> dict[str, str]:
    """name -> start text of every parameter, read from modelDescription.xml with lxml."""
    with zipfile.ZipFile(fmu) as zf:
        root = etree.fromstring(zf.read("modelDescription.xml"))
    out = {}
    for sv in root.iter("ScalarVariable"):
        if sv.get("causality") == "parameter":
            typed = next(c for c in sv if isinstance(c.tag, str))
            out[sv.get("name")] = typed.get("start")
    return out


@pytest.fixture(scope="module")
def packages(tmp_path_factory):
    out = tmp_path_factory.mktemp("ssv")
    fmus = project_fmus()
    values = closed_loop_parameters(fmus)
    heavier = dict(values, **{"plant.m_b": values["plant.m_b"] * 1.5})
    return {"fmus": fmus, "values": values,
            "bare": export_ssp(fmus, out / "bare.ssp"),
            "full": export_ssp(fmus, out / "full.ssp", values),
            "heavier": export_ssp(fmus, out / "heavier.ssp", heavier),
            "hifi": export_ssp(fmus, out / "hifi.ssp", closed_loop_parameters(fmus, "hifi"),
                               system="hifi")}


@pytest.mark.parametrize("system", ["default", "hifi"])
def test_every_parameter_is_bound_as_ssv(packages, tmp_path, system):
    from verifier.system.closed_loop import closed_loop_fmus
    fmus = closed_loop_fmus(packages["fmus"], system)
    with zipfile.ZipFile(packages["full" if system == "default" else "hifi"]) as zf:
        ssd = etree.fromstring(zf.read("SystemStructure.ssd"))
        ssvs = {n: zf.read(n) for n in zf.namelist() if n.endswith(".ssv")}
    assert set(ssvs) == {f"resources/{c}.ssv" for c in
                         ("scenario", "plant", "sensors", "controller")}
    schema = etree.XMLSchema(etree.parse(str(SCHEMA_DIR / "SystemStructureParameterValues.xsd")))
    for data in ssvs.values():
        schema.assertValid(etree.fromstring(data))
        assert data.count(b"<ssv:Parameter ") > 10    # the standard prefix, literally
    for comp in ssd.iter(f"{{{NS_SSD}}}Component"):
        binding = comp.find(f"{{{NS_SSD}}}ParameterBindings/{{{NS_SSD}}}ParameterBinding")
        assert binding.get("source") == f"resources/{comp.get('name')}.ssv"
    # the values are the modelDescription start values, every one of them
    for inst, fmu in fmus.items():
        root = etree.fromstring(ssvs[f"resources/{inst}.ssv"])
        written = {p.get("name"): next(c for c in p if isinstance(c.tag, str)).get("value")
                   for p in root.iter(f"{{{NS_SSV}}}Parameter")}
        starts = _md_parameters(fmu)
        assert set(written) == set(starts)
        for name, text in starts.items():
            if text in ("true", "false"):
                assert written[name] == text, name
            else:
                assert float(written[name]) == float(text), name
    if system == "hifi":
        assert fmus["plant"].name == "PlantHiFi.fmu" and b'name="BalancingRobotHiFi"' in \
            zipfile.ZipFile(packages["hifi"]).read("SystemStructure.ssd")
        return
    # design gains and sensor specs are among them
    values = packages["values"]
    assert {"controller.K_1", "controller.M_4_3", "controller.Ad_2_2", "sensors.gyro_sensitivity",
            "plant.b_w", "plant.m_b"} <= set(values)
    system = read_ssp(packages["full"], tmp_path / "x")
    assert system.components["plant"].parameters["m_b"].value == values["plant.m_b"]


def test_the_bound_start_values_give_the_same_run(packages):
    bare = simulate(RUN, ssp=packages["bare"])
    full = simulate(RUN, ssp=packages["full"])
    assert full.parameters["controller.K_1"] == packages["values"]["controller.K_1"]
    np.testing.assert_array_equal(full["plant.x_t"].values, bare["plant.x_t"].values)


def test_an_ssv_value_changes_the_run(packages):
    nominal = simulate(RUN, ssp=packages["full"])
    heavier = simulate(RUN, ssp=packages["heavier"])
    m_b = packages["values"]["plant.m_b"] * 1.5
    assert heavier.parameters["plant.m_b"] == m_b
    assert np.max(np.abs(heavier["plant.theta"].values - nominal["plant.theta"].values)) > 1e-4
    # the same as setting the value as an override on the nominal package
    override = simulate(RUN, ssp=packages["full"], parameters={"plant.m_b": f"{m_b!r} kg"})
    np.testing.assert_array_equal(heavier["plant.theta"].values, override["plant.theta"].values)
