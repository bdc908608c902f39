"""Master algorithm on tiny compiled FMUs whose exact discrete behaviour is known.

The loop is an integrator plant x' = u (a component with a continuous state) and a sampled
gain controller u = -g x. With the input held over each step h the integrator is exact, so
each scheme has a closed-form recurrence (x_0 = 1):

* Gauss-Seidel (derived order: the stateful plant first, the controller reads its newest
  output): u_k = -g x_k, x_k+1 = (1 - g h) x_k  - no added latency;
* Jacobi (everyone reads the outputs at t_k): u_k = -g x_k-1 (u_0 = -g x_0 from
  initialization), x_k+1 = x_k - g h x_k-1  - one step of latency at the controller.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from test_master_toyfmu import toy_ssp
from verifier.errors import InputError
from verifier.log import read_log
from verifier.master import simulate
from verifier.scenario import Scenario

G = 20.0
H = 1e-3
N = 500

LOOP = [("plant", "y", "ctrl", "u"), ("ctrl", "y", "plant", "u"),
        ("ctrl", "steps", "plant", "iu"), ("ctrl", "positive", "plant", "bu")]


@pytest.fixture(scope="module")
def loop_ssp(tmp_path_factory):
    out = tmp_path_factory.mktemp("toyloop")
    return toy_ssp(out, {"plant": "integrator", "ctrl": "sampled"}, LOOP,
                   parameters={"plant.x0": 1.0, "ctrl.k": -G})


def expected(scheme: str) -> np.ndarray:
    x = np.empty(N + 1)
    x[0] = 1.0
    if scheme == "gauss-seidel":
        for k in range(N):
            x[k + 1] = x[k] * (1 - G * H)
    else:
        x[1] = x[0] * (1 - G * H)
        for k in range(1, N):
            x[k + 1] = x[k] - G * H * x[k - 1]
    return x


@pytest.mark.parametrize("scheme", ["gauss-seidel", "jacobi"])
def test_scheme_latency_matches_recurrence(loop_ssp, scheme):
    r = simulate(Scenario(duration=N * H, step=H), ssp=loop_ssp, scheme=scheme)
    assert r.status == "completed", r.message
    np.testing.assert_allclose(r["plant.y"].values, expected(scheme), rtol=1e-13, atol=1e-15)
    # the other scheme's recurrence is clearly different: the latency is what differs
    other = expected("jacobi" if scheme == "gauss-seidel" else "gauss-seidel")
    assert np.max(np.abs(r["plant.y"].values - other)) > 1e-4
    # time grid t0 + k h exactly, never accumulated
    np.testing.assert_array_equal(r["plant.y"].t, np.arange(N + 1) * H)
    if scheme == "gauss-seidel":
        assert r.order == ["plant", "ctrl"]


def test_explicit_order_reads_newest_values(loop_ssp):
    # controller first: it samples x_k before the plant steps, the plant then reads u_k
    r = simulate(Scenario(duration=N * H, step=H), ssp=loop_ssp, order=["ctrl", "plant"])
    assert r.order == ["ctrl", "plant"]
    np.testing.assert_allclose(r["plant.y"].values, expected("gauss-seidel"), rtol=1e-13)


def test_integer_and_boolean_connections(loop_ssp):
    r = simulate(Scenario(duration=N * H, step=H), ssp=loop_ssp, scheme="jacobi")
    steps = r["ctrl.steps"].values
    np.testing.assert_array_equal(steps, np.arange(N + 1))
    # Jacobi: the plant's input at point k is the controller's output at point k
    np.testing.assert_array_equal(r["plant.iu"].values, steps)
    # and the plant copies its input over each step: iy(k+1) = iu(k)
    np.testing.assert_array_equal(r["plant.iy"].values[1:], r["plant.iu"].values[:-1])
    assert r["plant.bu"].values.dtype == bool
    np.testing.assert_array_equal(r["plant.bu"].values, r["ctrl.positive"].values)


def test_log_holds_what_the_result_holds(loop_ssp, tmp_path):
    from mcap.reader import make_reader

    log = tmp_path / "toy.mcap"
    r = simulate(Scenario(duration=N * H, step=H, seed=3), ssp=loop_ssp, log=log,
                 scheme="jacobi")
    data = read_log(log)
    assert data.status == "completed" and not data.truncated
    assert set(data.signals) == set(r.signals)
    for name, sig in r.signals.items():
        np.testing.assert_array_equal(data[name].values, sig.values)  # bit-exact floats
        np.testing.assert_array_equal(data[name].t, sig.t)
    assert data["plant.y"].unit == "m"
    run = data.metadata["run"]
    assert run["scheme"] == "jacobi" and run["steps"] == str(N) and run["seed"] == "3"
    assert set(json.loads(json.dumps(data.metadata["sha256"]))) == {"plant", "ctrl", "ssp"}
    # every message decodes by its schema in the file (mcap-protobuf-support, no project
    # code) to the result's values; log_time = time zero + t in ns
    from mcap_protobuf.decoder import DecoderFactory
    with open(log, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert {c.compression for c in summary.chunk_indexes} == {"lz4"}
        zero = int(next(m for m in reader.iter_metadata() if m.name == "time")
                   .metadata["zero_ns"])
        k = 0
        for _, channel, message, doc in reader.iter_decoded_messages(topics=["/plant"]):
            assert message.log_time == zero + round(doc.t * 1e9)
            assert doc.y == r["plant.y"].values[k] and doc.bu == r["plant.bu"].values[k]
            k += 1
        assert k == N + 1


def test_fmi_error_mid_run_is_a_clean_stop(tmp_path):
    ssp = toy_ssp(tmp_path, {"plant": "integrator", "ctrl": "sampled"}, LOOP,
                  parameters={"plant.x0": 1.0, "ctrl.k": -G, "ctrl.fail_time": 0.2})
    log = tmp_path / "fail.mcap"
    r = simulate(Scenario(duration=N * H, step=H), ssp=ssp, log=log)
    assert r.status == "error"
    assert "ctrl" in r.message and "injected fault" in r.message
    data = read_log(log)
    assert data.status == "error"
    assert data["plant.y"].t[-1] == pytest.approx(0.2)
    assert len(data["ctrl.y"]) == len(data["plant.y"]) == 201
    assert [e.kind for e in data.events] == ["error"]
    # data up to the failure equals the undisturbed recurrence
    np.testing.assert_allclose(data["plant.y"].values, expected("gauss-seidel")[:201],
                               rtol=1e-13)


def test_algebraic_loop_is_reported_with_its_variables(tmp_path):
    ssp = toy_ssp(tmp_path, {"a": "feedthrough", "b": "feedthrough"},
                  [("a", "y", "b", "u"), ("b", "y", "a", "u")])
    log = tmp_path / "never.mcap"
    with pytest.raises(InputError) as exc:
        simulate(Scenario(duration=0.01), ssp=ssp, log=log, scheme="jacobi")
    assert "algebraic loop" in str(exc.value)
    assert "a.y -> b.u -> b.y -> a.u -> a.y" in str(exc.value) or \
        "b.y -> a.u -> a.y -> b.u -> b.y" in str(exc.value) or \
        "a.u -> a.y -> b.u -> b.y -> a.u" in str(exc.value) or \
        "b.u -> b.y -> a.u -> a.y -> b.u" in str(exc.value)
    assert not log.exists() and not log.with_name(log.name + ".partial").exists()


def test_missing_dependencies_attribute_means_depends_on_all(tmp_path):
    # the integrator's initial output depends on its parameter only, so the loop resolves ...
    ok = toy_ssp(tmp_path / "ok", {"a": "integrator", "b": "sampled"},
                 [("a", "y", "b", "u"), ("b", "y", "a", "u")])
    assert simulate(Scenario(duration=0.01), ssp=ok, scheme="jacobi").status == "completed"
    # ... but without the dependencies attribute an output depends on every input
    bad = toy_ssp(tmp_path / "bad", {"a": ("integrator", {"drop_dependencies": True}),
                                     "b": "sampled"},
                  [("a", "y", "b", "u"), ("b", "y", "a", "u")])
    with pytest.raises(InputError, match="algebraic loop"):
        simulate(Scenario(duration=0.01), ssp=bad, scheme="jacobi")


def test_stateless_cycle_needs_an_explicit_order(tmp_path):
    # two sampled components whose initial outputs depend on no input: no algebraic loop,
    # but no continuous state to cut the feedback at either
    ssp = toy_ssp(tmp_path, {"a": ("sampled", {"y_init": ""}), "b": ("sampled", {"y_init": ""})},
                  [("a", "y", "b", "u"), ("b", "y", "a", "u")])
    with pytest.raises(InputError, match="--order"):
        simulate(Scenario(duration=0.01), ssp=ssp, scheme="gauss-seidel")
    r = simulate(Scenario(duration=0.01), ssp=ssp, order="b,a")
    assert r.status == "completed" and r.order == ["b", "a"]
    with pytest.raises(InputError, match="did you mean 'a'"):
        simulate(Scenario(duration=0.01), ssp=ssp, order="b,aa")
    with pytest.raises(InputError, match="misses a"):
        simulate(Scenario(duration=0.01), ssp=ssp, order="b")


def test_unit_conversion_across_a_connection(tmp_path):
    # y in m feeds u in cm: the master converts with the unit definitions (factor 100)
    ssp = toy_ssp(tmp_path, {"src": "integrator", "dst": ("sampled", {"unit": "cm"})},
                  [("src", "y", "dst", "u")], parameters={"src.x0": 0.25})
    r = simulate(Scenario(duration=0.01), ssp=ssp)
    np.testing.assert_allclose(r["dst.u"].values, 25.0)


@pytest.mark.parametrize("overrides, needle", [
    ({"plant.x00": "1 m"}, "did you mean 'x0'"),
    ({"plnt.x0": "1 m"}, "did you mean 'plant'"),
    ({"plant.x0": "1 s"}, "wrong dimension"),
    ({"plant.x0": 1.0}, "missing unit"),
    ({"plant.x0": True}, "boolean"),
    ({"plant.y": "1 m"}, "only parameters, inputs and start values"),
    ({"plant.steps": 3}, "only parameters, inputs and start values"),
    ({"x0": 1}, "component.variable"),
])
def test_bad_overrides_are_input_errors(loop_ssp, tmp_path, overrides, needle):
    log = tmp_path / "never.mcap"
    with pytest.raises(InputError, match=needle):
        simulate(Scenario(duration=0.01), ssp=loop_ssp, parameters=overrides, log=log)
    assert not log.exists()


def test_override_with_unit_is_converted(loop_ssp):
    r = simulate(Scenario(duration=0.002), ssp=loop_ssp, parameters={"plant.x0": "50 cm"})
    assert r["plant.y"].values[0] == pytest.approx(0.5)


@pytest.mark.parametrize("kwargs, needle", [
    ({"step": -1e-3}, "step must be positive"),
    ({"duration": 0.0}, "stop time must be after the start"),
    ({"duration": 0.0105}, "whole number of steps"),
    ({"scheme": "jacobbi"}, "did you mean 'jacobi'"),
    ({"scheme": "jacobi", "order": ["plant", "ctrl"]}, "Gauss-Seidel scheme only"),
])
def test_bad_run_settings(loop_ssp, kwargs, needle):
    with pytest.raises(InputError, match=needle):
        simulate(Scenario(duration=0.01), ssp=loop_ssp, **kwargs)


def test_unsupported_fmus_are_refused(tmp_path):
    me = toy_ssp(tmp_path / "me", {"a": ("sampled", {"interface": "ModelExchange"})}, [])
    with pytest.raises(InputError, match="no co-simulation interface"):
        simulate(Scenario(duration=0.01), ssp=me)
    tool = toy_ssp(tmp_path / "tool", {"a": ("sampled", {"cs_attributes":
                                                        ' needsExecutionTool="true"'})}, [])
    with pytest.raises(InputError, match="needsExecutionTool"):
        simulate(Scenario(duration=0.01), ssp=tool)
    once = toy_ssp(tmp_path / "once", {
        "a": ("sampled", {"cs_attributes": ' canBeInstantiatedOnlyOncePerProcess="true"'})}, [])
    # the same FMU twice in one system
    from verifier.system import read_ssp, write_ssp
    system = read_ssp(once, tmp_path / "x")
    comp = system.components["a"]
    from dataclasses import replace
    system.components["b"] = replace(comp, name="b")
    twice = write_ssp(system, tmp_path / "twice.ssp")
    with pytest.raises(InputError, match="canBeInstantiatedOnlyOncePerProcess"):
        simulate(Scenario(duration=0.01), ssp=twice)


def test_cli_one_line_errors(loop_ssp, tmp_path):
    scen = tmp_path / "s.yaml"
    scen.write_text("scenario:\n  duration: 0.01 s\n")

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "verifier.cli", "simulate", str(scen),
                               "--ssp", str(loop_ssp), *args], capture_output=True, text=True,
                              cwd=tmp_path)

    r = cli("--log", str(tmp_path / "ok.mcap"))
    assert r.returncode == 0, r.stderr
    assert read_log(tmp_path / "ok.mcap").status == "completed"
    r = cli("--set", "plant.x00=1 m", "--log", str(tmp_path / "bad.mcap"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "did you mean 'x0'" in r.stderr
    assert not (tmp_path / "bad.mcap").exists()
    r = cli("--set", "ctrl.fail_time=5 ms", "--log", str(tmp_path / "fail.mcap"))
    assert r.returncode == 1 and r.stderr.count("\n") == 1, r.stderr
    assert "fmi2Error" in r.stderr and "t = 0.005 s" in r.stderr
    assert read_log(tmp_path / "fail.mcap").status == "error"
