"""``verify build``: four FMUs and the SSP of the closed loop with every parameter as SSV."""

import pytest

from verifier.cli import main
from verifier.design import design_controller
from verifier.system import read_ssp
from verifier.vehicle import load_vehicle


def test_build_writes_ssp_with_every_parameter_value(tmp_path):
    assert main(["build", "--out", str(tmp_path)]) == 0
    for name in ("Plant", "Sensors", "Controller", "Scenario"):
        assert (tmp_path / f"{name}.fmu").is_file()
    system = read_ssp(tmp_path / "BalancingRobot.ssp", extract_dir=tmp_path / "x")
    comps = system.components
    v, d = load_vehicle(), design_controller()
    plant, ctrl, sens = comps["plant"].parameters, comps["controller"].parameters, \
        comps["sensors"].parameters
    assert plant["m_b"].value == pytest.approx(v.m_b)
    assert plant["torque_max"].value == pytest.approx(v.torque_max)
    assert [ctrl[f"K_{i}"].value for i in range(1, 5)] == pytest.approx(list(d.K), rel=1e-15)
    assert ctrl["M_3_1"].value == pytest.approx(d.M[2, 0], rel=1e-15)
    assert sens["gyro_sensitivity"].value == pytest.approx(v.gyro_sensitivity)
    assert plant["m_b"].unit == "kg"
    # the same loop on the high-fidelity plant, with its hifi: values of the vehicle file
    assert (tmp_path / "PlantHiFi.fmu").is_file()
    hifi = read_ssp(tmp_path / "BalancingRobotHiFi.ssp", extract_dir=tmp_path / "y")
    assert hifi.components["plant"].source.endswith("PlantHiFi.fmu")
    hp = hifi.components["plant"].parameters
    assert hp["k_e"].value == pytest.approx(v.hifi.k_e)
    assert hp["motor1_scale"].value == pytest.approx(1 + v.hifi.motor_spread)
    assert hifi.components["controller"].parameters["K_1"].value == pytest.approx(d.K[0],
                                                                                 rel=1e-15)
