"""A run that changes controller.period gets the LQG designed for that period, not the
gains built for 1 ms (they would make another, unverified controller)."""

import pytest

from test_master_toyfmu import project_ssp
from verifier.design import DesignInputs, design_controller
from verifier.log import read_log
from verifier.master import simulate
from verifier.scenario import scenario_from_text

SCENARIO = """
scenario:
  duration: 0.05 s
  parameters:
    controller.period: {period}
"""


def _params(tmp_path, period, overrides=None):
    log = tmp_path / f"run-{period.replace(' ', '')}.mcap"
    r = simulate(scenario_from_text(SCENARIO.format(period=period)), ssp=project_ssp(), log=log,
                 parameters=overrides)
    assert r.status == "completed", r.message
    # the log records the values the run set (repr text); unset ones keep the built values
    return {k: float(v) for k, v in read_log(log).metadata["parameters"].items()
            if k.startswith("controller.") and v not in ("True", "False")}


def test_period_override_rederives_the_gains(tmp_path):
    p = _params(tmp_path, "2 ms")
    d2 = design_controller(None, DesignInputs(period=2e-3))
    assert p["controller.period"] == pytest.approx(2e-3)
    assert [p[f"controller.K_{i}"] for i in range(1, 5)] == pytest.approx(list(d2.K), rel=1e-15)
    assert p["controller.M_3_1"] == pytest.approx(d2.M[2, 0], rel=1e-15)
    assert p["controller.Ad_2_4"] == pytest.approx(d2.Ad[1, 3], rel=1e-15)
    d1 = design_controller()
    assert p["controller.K_1"] != pytest.approx(d1.K[0], rel=1e-6)


def test_explicit_gains_are_left_alone(tmp_path):
    d1 = design_controller()
    p = _params(tmp_path, "2 ms", overrides={"controller.K_1": "-0.5 N"})
    assert p["controller.K_1"] == pytest.approx(-0.5)
    assert p.get("controller.K_2", d1.K[1]) == pytest.approx(d1.K[1], rel=1e-15)
    assert p.get("controller.M_3_1", d1.M[2, 0]) == pytest.approx(d1.M[2, 0], rel=1e-15)
