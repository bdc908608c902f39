"""Generate ``schema.json`` from ``schema_base.json`` and the operator registry.

The hand-written base holds everything but the check operators and the master's schemes
(:data:`verifier.scenario.SCHEMES`); each operator of
:mod:`verifier.requirements.operators` adds its body's schema fragment (and the ``$defs``
it refers to), so an operator is described in its own module only. ``schema.json`` stays
committed (editors point at it); a test fails when it is stale. Regenerate it with::

    python -m verifier.requirements.schema_gen
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

from ..scenario import SCHEMES
from .operators import OPERATORS

#: the command that regenerates the committed file (named by the staleness test)
COMMAND = "python -m verifier.requirements.schema_gen"


def _base() -> dict:
    text = resources.files("verifier.requirements").joinpath("schema_base.json") \
        .read_text("utf-8")
    return json.loads(text)


def generate() -> dict:
    """The requirement-file schema: the base with every registered operator."""
    doc = _base()
    doc.pop("$comment", None)
    defs = doc["$defs"]
    req = defs["requirement"]
    listed = [op for op in OPERATORS.values() if op.listed]
    props = dict(req["properties"])
    props.update({op.name: op.schema() for op in listed})
    # one operator per requirement; the keys before "properties" keep their order
    defs["requirement"] = {**{k: v for k, v in req.items() if k != "properties"},
                           "oneOf": [{"required": [op.name]} for op in listed],
                           "properties": props}
    for op in OPERATORS.values():
        for name, fragment in op.defs().items():
            if name in defs and defs[name] != fragment:
                raise ValueError(f"operators disagree on the schema definition '{name}'")
            defs[name] = fragment
        if not op.listed:   # a top-level block (baseline:) in its place of the base
            doc["properties"][op.name] = op.schema()
    # the master's schemes, so that the schema never lags behind what the master runs
    defs["scenario"]["properties"]["scheme"]["enum"] = list(SCHEMES)
    return doc


def render() -> str:
    """``schema.json``'s text: the generated schema, indented, one final newline."""
    return json.dumps(generate(), indent=2, ensure_ascii=False) + "\n"


def path() -> Path:
    """Where the committed ``schema.json`` is."""
    return Path(__file__).with_name("schema.json")


def main() -> None:
    """Write ``schema.json`` beside this module."""
    path().write_text(render(), encoding="utf-8")
    print(f"wrote {path()}")


if __name__ == "__main__":
    main()
