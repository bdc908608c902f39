"""Orders derived from the connection graph (no FMUs): Gauss-Seidel and initialization."""

import pytest

from verifier.errors import InputError
from verifier.master.graph import (check_order, find_cycle, gauss_seidel_order,
                                   initialization_order, topological_order)

LOOP = [("scenario", "plant"), ("controller", "plant"), ("plant", "sensors"),
        ("sensors", "controller"), ("scenario", "controller"), ("plant", "controller")]
NAMES = ["scenario", "plant", "sensors", "controller"]


def test_closed_loop_order_cuts_at_the_plant():
    order, cut = gauss_seidel_order(NAMES, LOOP, stateful=["plant"])
    assert order == ["plant", "scenario", "sensors", "controller"]
    assert cut == {("scenario", "plant"), ("controller", "plant")}


def test_order_does_not_depend_on_listing_order_of_edges():
    order, _ = gauss_seidel_order(NAMES, list(reversed(LOOP)), stateful=["plant"])
    assert order == ["plant", "scenario", "sensors", "controller"]


def test_two_stateful_components_and_a_chain():
    edges = [("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")]
    order, cut = gauss_seidel_order(["d", "c", "b", "a"], edges, stateful=["a", "c"])
    assert order == ["c", "a", "d", "b"]  # stateful first, then the rest in listing order
    assert cut == {("b", "c"), ("c", "a")}


def test_cycle_without_state_is_reported_with_its_members():
    with pytest.raises(InputError) as exc:
        gauss_seidel_order(["x", "y", "z"], [("x", "y"), ("y", "z"), ("z", "y")], stateful=[])
    msg = str(exc.value)
    assert "y -> z -> y" in msg or "z -> y -> z" in msg
    assert "--order" in msg and "x" not in msg.split("(")[1].split(")")[0]


def test_topological_and_cycles():
    assert topological_order(["c", "b", "a"], {"b": ["a"], "c": ["b"]}) == ["a", "b", "c"]
    assert topological_order(["a"], {"a": ["a"]}) is None
    assert find_cycle(["a", "b"], {"a": ["b"]}) is None
    assert find_cycle(["a", "b", "c"], {"b": ["a"], "c": ["b"], "a": ["c"]}) in (
        ["a", "b", "c", "a"], ["b", "c", "a", "b"], ["c", "a", "b", "c"])


def test_initialization_order_and_algebraic_loop():
    deps = {"ctrl.u": {"plant.y"}, "ctrl.y": {"ctrl.u"}, "plant.u": {"ctrl.y"},
            "plant.y": set()}
    order = initialization_order(["ctrl.y", "plant.u", "ctrl.u", "plant.y"], deps)
    assert order.index("plant.y") < order.index("ctrl.u") < order.index("ctrl.y") \
        < order.index("plant.u")
    deps["plant.y"] = {"plant.u"}
    with pytest.raises(InputError, match="algebraic loop in initialization: "):
        initialization_order(["ctrl.y", "plant.u", "ctrl.u", "plant.y"], deps)


def test_check_order():
    assert check_order([" b", "a "], ["a", "b"]) == ["b", "a"]
    with pytest.raises(InputError, match="twice"):
        check_order(["a", "a", "b"], ["a", "b"])
    with pytest.raises(InputError, match="misses b"):
        check_order(["a"], ["a", "b"])
    with pytest.raises(InputError, match="did you mean 'plant'"):
        check_order(["plnt", "a"], ["plant", "a"])
