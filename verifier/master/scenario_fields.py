"""Scenario fields that only our own FMUs consume (``setpoint``, ``push``, ``initial_state``,
``seed``): on a system without their target they would silently do nothing, so a field the
scenario sets and nothing in the system consumes is refused, naming its file and line."""

from __future__ import annotations

from functools import lru_cache

from ..errors import InputError

#: scenario field -> prefixes of the parameters it sets (verifier.scenario.scenario_parameters)
_TARGETS = {"setpoint": ("scenario.setpoint_kind", "scenario.value", "scenario.step_time",
                         "scenario.initial", "scenario.final", "scenario.amplitude",
                         "scenario.period", "scenario.offset", "scenario.phase",
                         "scenario.ramp_start", "scenario.slope", "scenario.table_"),
            "push": ("scenario.push_",),
            "initial_state": ("plant.",),
            "seed": ("sensors.seed",)}


def given_fields(scenario) -> dict[str, int | None]:
    """Fields among ``setpoint``, ``push``, ``initial_state``, ``seed`` that the scenario sets,
    with their line in its file (None when it has no text; a Scenario built in Python is
    judged by its values: a non-empty initial state, a push, a non-default setpoint)."""
    out: dict[str, int | None] = {}
    if scenario.text:
        return dict(_field_lines(scenario.text))
    from ..scenario import Scenario, Setpoint
    default = Scenario()
    if scenario.initial_state:
        out["initial_state"] = None
    if scenario.push is not None:
        out["push"] = None
    if scenario.setpoint != Setpoint():
        out["setpoint"] = None
    # a Scenario built in Python always carries a seed (it is also the run's recorded seed):
    # only a seed written in a file is taken as meant for the sensors
    del default
    return out


@lru_cache(maxsize=16)
def _field_lines(text: str) -> tuple[tuple[str, int], ...]:
    """``(field, line)`` of the fields of :data:`_TARGETS` the text's scenario block sets.
    Cached: every run of a sweep or campaign has the same text, and composing the whole
    file again per run cost about 7 ms for a shipped file (seconds for one of 5,000
    requirements); libyaml's composer (20x faster) when PyYAML has it: the text was parsed
    and checked already, only key lines are read here."""
    import yaml
    root = None
    # libyaml first; should it refuse what the pure-Python parser (the file's own loader)
    # accepted, the pure-Python composer reads it, so no field goes unchecked
    for loader in dict.fromkeys((getattr(yaml, "CSafeLoader", yaml.SafeLoader), yaml.SafeLoader)):
        try:
            root = yaml.compose(text, Loader=loader)
            break
        except yaml.YAMLError:
            continue
    block = _child(root, "scenario")
    out = []
    for key in _TARGETS:
        node = _key_node(block, key)
        if node is not None:
            out.append((key, node.start_mark.line + 1))
    return tuple(out)


def _key_node(mapping, key):
    if mapping is None or not hasattr(mapping, "value") or not isinstance(mapping.value, list):
        return None
    for k, _ in mapping.value:
        if getattr(k, "value", None) == key:
            return k
    return None


def _child(mapping, key):
    if mapping is None or not isinstance(getattr(mapping, "value", None), list):
        return None
    for k, v in mapping.value:
        if getattr(k, "value", None) == key:
            return v
    return None


def check_consumed(scenario, derived: dict, insts: dict) -> None:
    """InputError for the first field the scenario sets whose parameters no component of
    ``insts`` has (``derived``: the parameters of the scenario's fields)."""
    for field, line in given_fields(scenario).items():
        keys = [k for k in derived if k.startswith(_TARGETS[field])]
        if field == "setpoint":
            keys = [k for k in keys if not k.startswith("scenario.push_")]
        consumed = [k for k in keys if k.partition(".")[0] in insts and
                    k.partition(".")[2] in insts[k.partition(".")[0]].variables]
        if keys and not consumed:
            comps = sorted({k.partition(".")[0] for k in keys})
            raise InputError(
                f"nothing in the system consumes '{field}': it sets parameters of the "
                f"component{'s' if len(comps) > 1 else ''} {', '.join(comps)} "
                f"({', '.join(keys[:3])}{', ...' if len(keys) > 3 else ''}), which the system "
                f"({', '.join(insts)}) does not have; remove it, or set the system's own "
                "variables under scenario.parameters",
                file=scenario.file, line=line, field=f"scenario.{field}")
