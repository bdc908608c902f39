"""Conventions of the check-operator registry (in the style of python-control's
kwargs_test.py): every registered operator carries each part of its contract, and the
committed schema.json is the one the registry generates."""

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from verifier.requirements import schema_gen  # noqa: E402
from verifier.requirements.evaluate import RequirementResult  # noqa: E402
from verifier.requirements.operators import CHECKS, OPERATORS, CheckOperator  # noqa: E402

TESTS = Path(__file__).resolve().parent


def _test_texts() -> str:
    return "\n".join(p.read_text("utf-8", errors="replace") for p in TESTS.glob("test_*.py")
                     if p.name != Path(__file__).name)


def test_committed_schema_is_the_generated_one():
    committed = schema_gen.path().read_text("utf-8")
    assert committed == schema_gen.render(), (
        f"verifier/requirements/schema.json is stale: regenerate it with `{schema_gen.COMMAND}`")


def test_schema_lists_exactly_the_registered_operators():
    doc = json.loads(schema_gen.path().read_text("utf-8"))
    req = doc["$defs"]["requirement"]
    assert [alt["required"] for alt in req["oneOf"]] == [[n] for n in CHECKS]
    for name, op in OPERATORS.items():
        where = req["properties"] if op.listed else doc["properties"]
        assert where.get(name) == op.schema(), name
        for ref, fragment in op.defs().items():
            assert doc["$defs"][ref] == fragment


@pytest.mark.parametrize("name", list(OPERATORS))
def test_every_operator_has_its_parts(name):
    op = OPERATORS[name]
    assert op.name == name and isinstance(op, CheckOperator)
    assert op.description.strip().endswith("."), "a one-sentence description"
    assert type(op).evaluate is not CheckOperator.evaluate, "an evaluation"
    assert type(op).schema is not CheckOperator.schema, "a schema fragment"
    # early stop: how the operator decides on the data of a run so far (an operator that
    # cannot decide early returns None and its docstring says why)
    assert type(op).decide is not CheckOperator.decide, "an early decision (decide)"
    assert (type(op).decide.__doc__ or "").strip(), "decide says how it decides"
    if op.listed:
        assert op.array_api() and op.unit_api(), "functions in the Python APIs"
        assert name in op.array_api() and name in op.unit_api()
        for fn in (*op.array_api().values(), *op.unit_api().values()):
            assert (fn.__doc__ or "").strip(), f"{fn.__name__} has a docstring"


@pytest.mark.parametrize("name", list(OPERATORS))
def test_every_operator_plots(name):
    op = OPERATORS[name]
    t = np.linspace(0.0, 1.0, 11)
    data = {"t": t, "y": (t > 0.5).astype(float), "reference": None,
            "lower": np.full(11, -1.0), "upper": np.full(11, 1.0), "deadline": 0.5}
    result = RequirementResult(id="r", text="", source="", check=name, signal="a.b",
                               reference=None, passed=True, margin=None, unit="m",
                               worst_time=None, message="")
    fig, ax = plt.subplots()
    try:
        op.plot(ax, data, result)
        assert ax.lines, "the operator draws the signal"
        assert ax.get_ylabel(), "and names its axis"
    finally:
        plt.close(fig)


@pytest.mark.parametrize("name", list(OPERATORS))
def test_every_operator_is_tested(name):
    text = _test_texts()
    used = f"{name}:" in text or f"{name}(" in text
    assert used, f"no test writes a '{name}:' requirement or calls {name}()"
