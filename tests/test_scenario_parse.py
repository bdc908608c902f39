"""Scenario block parsing: units to SI, defaults, file:line errors."""

import math

import numpy as np
import pytest

from verifier.errors import InputError
from verifier.scenario import (Push, load_scenario_file, scenario_from_text,
                               scenario_parameters)

PAPER_SINE = """\
scenario:
  duration: 30 s
  step: 1 ms
  scheme: gauss-seidel
  seed: 7
  initial_state: {x_t: 10 cm, theta: 5 deg}
  setpoint:
    kind: sine
    amplitude: 0.5 m
    period: 15 s
  push: {time: 5 s, force: 4 N, duration: 100 ms}
  parameters:
    plant.b_w: 0.02 N*m*s/rad
    controller.full_state: true
"""


def test_paper_sine_scenario_in_si():
    s = scenario_from_text(PAPER_SINE)
    assert s.duration == 30.0 and s.step == pytest.approx(1e-3) and s.seed == 7
    assert s.n_steps == 30000
    assert s.initial_state == {"x_t": pytest.approx(0.1), "theta": pytest.approx(math.radians(5))}
    assert s.push == Push(time=5.0, force=4.0, duration=pytest.approx(0.1))
    assert s.parameters["plant.b_w"] == pytest.approx(0.02)
    assert s.parameters["controller.full_state"] is True
    t = np.array([0.0, 3.75, 7.5, 11.25])
    np.testing.assert_allclose(s.setpoint.value(t), [0.0, 0.5, 0.0, -0.5], atol=1e-12)
    assert s.push.value(5.05) == 4.0 and s.push.value(5.1) == 0.0 and s.push.value(4.99) == 0.0


def test_defaults():
    s = scenario_from_text("scenario: {duration: 2 s}")
    assert (s.step, s.scheme, s.seed, s.start) == (1e-3, "gauss-seidel", 1, 0.0)
    assert s.setpoint.value(1.0) == 0.0 and s.push is None


@pytest.mark.parametrize("setpoint, t, expected", [
    ("{kind: step, time: 1 s, final: 20 cm}", [0.5, 1.0, 2.0], [0.0, 0.2, 0.2]),
    ("{kind: ramp, start: 1 s, slope: 10 cm/s, initial: 1 m}", [0.0, 2.0], [1.0, 1.1]),
    ("{kind: table, points: [[0 s, 0 m], [2 s, 1 m], [4 s, 0 m]]}", [1.0, 3.0, 9.0],
     [0.5, 0.5, 0.0]),
    ("{kind: constant, value: 30 cm}", [0.0, 5.0], [0.3, 0.3]),
    ("0.3 m", [1.0], [0.3]),
])
def test_setpoint_kinds(setpoint, t, expected):
    s = scenario_from_text(f"scenario:\n  duration: 1 s\n  setpoint: {setpoint}\n")
    np.testing.assert_allclose(s.setpoint.value(np.array(t)), expected, atol=1e-12)


@pytest.mark.parametrize("body, line, needle", [
    ("  duration: 10\n", 2, "missing unit"),
    ("  duration: 10 m\n", 2, "wrong dimension"),
    ("  duration: 1 s\n  step: -1 ms\n", 3, "step must be positive"),
    ("  duration: -1 s\n", 2, "stop after start"),
    ("  duration: 1 s\n  scheme: jacoby\n", 3, "did you mean 'jacobi'"),
    ("  duration: 1 s\n  setpiont: 1 m\n", 3, "did you mean 'setpoint'"),
    ("  duration: 1 s\n  setpoint:\n    kind: sinus\n", 4, "did you mean 'sine'"),
    ("  duration: 1 s\n  setpoint:\n    kind: sine\n    amplitude: 1 m\n", 3, "needs 'period'"),
    ("  duration: 1 s\n  push: {time: 1 s, force: 2 N}\n", 3, "missing 'duration'"),
    ("  duration: 1 s\n  initial_state: {theta: 1 m}\n", 3, "wrong dimension"),
    ("  duration: 1 s\n  parameters:\n    b_w: 1\n", 4, "component.variable"),
    ("  duration: 1.0005 s\n", 2, "whole number of steps"),
    ("  duration: 1 s\n  setpoint: {kind: table, points: [[1 s, 0 m], [1 s, 1 m]]}\n", 3,
     "strictly increasing"),
])
def test_errors_name_file_and_line(body, line, needle):
    with pytest.raises(InputError) as exc:
        scenario_from_text("scenario:\n" + body, file="s.yaml")
    assert exc.value.file == "s.yaml" and exc.value.line == line
    assert needle in str(exc.value)


def test_load_file_keeps_text(tmp_path):
    p = tmp_path / "run.yaml"
    p.write_text(PAPER_SINE)
    s = load_scenario_file(p)
    assert s.text == PAPER_SINE and s.file == str(p)
    (tmp_path / "bad.yaml").write_text("requirements: []\n")
    with pytest.raises(InputError, match="scenario"):
        load_scenario_file(tmp_path / "bad.yaml")


def test_parameters_map_to_fmus():
    s = scenario_from_text(PAPER_SINE)
    p = scenario_parameters(s)
    assert p["sensors.seed"] == 7
    assert p["plant.x_t0"] == pytest.approx(0.1)
    assert p["scenario.setpoint_kind"] == 2
    assert p["scenario.amplitude"] == 0.5 and p["scenario.period"] == 15.0
    assert p["scenario.push_amplitude"] == 4.0 and p["scenario.push_time"] == 5.0
    assert p["plant.b_w"] == pytest.approx(0.02)


def test_one_did_you_mean_helper():
    import verifier.master.algorithm
    import verifier.master.checks
    import verifier.master.graph
    import verifier.scenario
    import verifier.system.closed_loop
    import verifier.system.ssp_read
    from verifier.names import did_you_mean

    for module in (verifier.scenario, verifier.master.checks, verifier.master.algorithm,
                   verifier.master.graph,
                   verifier.system.closed_loop, verifier.system.ssp_read):
        assert module.did_you_mean is did_you_mean, module.__name__


def test_cli_time_options_are_positive_quantities(tmp_path):
    import argparse

    from verifier.commands import simulate as command

    scen = tmp_path / "s.yaml"
    scen.write_text("scenario:\n  duration: 1 s\n")
    parser = argparse.ArgumentParser()
    command.add_arguments(parser)
    for option, text, needle in (("--step", "-1 ms", "must be positive"),
                                 ("--duration", "0 s", "must be positive"),
                                 ("--step", "1 m", "s")):
        with pytest.raises(InputError, match=needle) as info:
            command.run(parser.parse_args([str(scen), "--no-log", option, text]))
        assert info.value.field == option
