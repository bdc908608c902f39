"""Validate a requirement file against the JSON Schema shipped with the package.

The schema (``schema.json`` beside this module) is what editors use to autocomplete the
files; here its errors are mapped back to ``file:line`` through the line table of
:mod:`verifier.yamlfile` and rephrased as one sentence a user can act on.
"""

from __future__ import annotations

import json
import reprlib
from functools import lru_cache
from importlib import resources

import jsonschema
from jsonschema.exceptions import best_match

from ..scenario import did_you_mean
from ..yamlfile import Node

from .operators import CHECKS  # noqa: E402,F401  (the keys a requirement can name)


@lru_cache(maxsize=1)
def schema() -> dict:
    """The JSON Schema of requirement files (draft 2020-12)."""
    text = resources.files("verifier.requirements").joinpath("schema.json").read_text("utf-8")
    return json.loads(text)


@lru_cache(maxsize=1)
def _validator():
    return jsonschema.Draft202012Validator(schema())


def _dotted(path) -> str:
    return ".".join(str(p) for p in path)


def _leaf(error):
    """Descend through oneOf/anyOf to the most relevant sub-error."""
    while error.context:
        sub = best_match(error.context)
        if sub is None:
            break
        # keep the parent when the alternatives failed on the type (e.g. list vs mapping)
        if sub.validator == "type" and error.validator in ("oneOf", "anyOf") \
                and len(sub.absolute_path) == len(error.absolute_path):
            break
        error = sub
    return error


def _describe(error) -> tuple[str, str]:
    """(dotted path, message) for one jsonschema error."""
    path = _dotted(error.absolute_path)
    inst = error.instance
    sch = error.schema if isinstance(error.schema, dict) else {}
    v = error.validator
    if v == "additionalProperties" and isinstance(inst, dict):
        known = list(sch.get("properties", {}))
        extra = [k for k in inst if k not in known]
        key = extra[0] if extra else "?"
        sub = f"{path}.{key}" if path else key
        where = f" in '{path}'" if path else ""
        return sub, f"unknown key '{key}'{where}{did_you_mean(key, known)}"
    if v == "required":
        missing = error.message.split("'")[1] if "'" in error.message else error.message
        return path, f"missing '{missing}'"
    if sch.get("x-kind") == "value" or (v == "type" and _is_quantity_schema(error, "value")):
        return path, (f"expected a number with its unit (e.g. '10 cm'), or a bare number for a "
                      f"dimensionless quantity, got {inst!r}")
    if sch.get("x-kind") == "quantity" or (v == "type" and _is_quantity_schema(error)):
        if isinstance(inst, (int, float)) and not isinstance(inst, bool):
            key = path.rpartition(".")[2]
            unit = "s" if key in _TIME_FIELDS else "<unit>"
            return path, f"missing unit: write the quantity with its unit, e.g. '{inst} {unit}'"
        return path, f"expected a quantity with a unit (e.g. '10 cm'), got {_brief(inst)}"
    if v == "type":
        want = sch.get("type")
        want = " or ".join(want) if isinstance(want, list) else want
        names = {"object": "a mapping", "array": "a list", "string": "a text",
                 "integer": "an integer", "number": "a number", "boolean": "true or false"}
        return path, f"expected {names.get(want, want)}, got {_brief(inst)}"
    if v == "enum":
        options = [str(o) for o in sch.get("enum", [])]
        return path, (f"'{_clip(str(inst), 80)}' is not one of {', '.join(options)}"
                      f"{did_you_mean(str(inst), options)}")
    if v == "pattern":
        if "component.variable" in str(sch.get("description", "")):
            return path, f"'{_clip(str(inst), 80)}' is not a signal name 'component.variable' (e.g. plant.x_t)"
        return path, f"'{_clip(str(inst), 80)}' is not a valid identifier (letters, digits, '_', '-', '.')"
    if v in ("minItems", "minProperties", "minLength"):
        return path, "must not be empty"
    if v == "oneOf" and isinstance(inst, dict) and {"above", "below"} & set(inst):
        keys = [k for k in inst if k in ("above", "below")]
        if len(keys) == 2:
            return path, "give either 'above' or 'below', not both"
        return path, "give 'above' or 'below'"
    if v == "anyOf" and isinstance(inst, dict):
        return path, "give a bound: 'below' and/or 'above', or 'target' with 'band'"
    return path, _clip(error.message)


_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlevel = 2


def _brief(value) -> str:
    """A bounded repr: a message never prints a whole (alias-expanded) value."""
    return _REPR.repr(value)


def _clip(message: str, limit: int = 200) -> str:
    message = " ".join(message.split())
    return message if len(message) <= limit else message[:limit - 3] + "..."


#: fields whose quantity is a time (the hint of a missing unit says 's' for them only)
_TIME_FIELDS = ("duration", "step", "start", "from", "until", "within", "hold", "lag", "time",
                "period", "step_time", "ramp_start")


def _is_quantity_schema(error, kind: str = "quantity") -> bool:
    ref = error.schema.get("$ref", "") if isinstance(error.schema, dict) else ""
    return ref.endswith("/" + kind)


def validate(node: Node):
    """Raise the first schema violation of ``node`` (by line) as an InputError."""
    errors = list(_validator().iter_errors(node.value))
    if not errors:
        return
    described = []
    for err in errors:
        leaf = _leaf(err)
        path, msg = _describe(leaf)
        # an unknown key is usually the misspelling of a missing one: report it first
        first = 0 if leaf.validator == "additionalProperties" else 1
        described.append((first, node.line(path) or 0, -len(path), path, msg))
    described.sort(key=lambda d: d[:3])
    path, msg = described[0][3:]
    raise node.error(path, msg)


def precheck_requirements(node: Node):
    """Structure checks the schema would phrase badly: each requirement names exactly one
    known check, ids are unique. Raises InputError at the offending line."""
    doc = node.value
    if not isinstance(doc, dict):
        raise node.error("", "a requirement file is a mapping (id, title, scenario, "
                             "requirements, ...)")
    reqs = doc.get("requirements")
    if reqs is None:
        return
    if not isinstance(reqs, list):
        raise node.error("requirements", "expected a list of requirements ('- id: ...')")
    seen: dict[str, int] = {}
    common = ("id", "text", "source", "expect", "reason", "show")
    for i, item in enumerate(reqs):
        path = f"requirements.{i}"
        if not isinstance(item, dict):
            raise node.error(path, "each requirement is a mapping with id, text, source and "
                                   "one check")
        checks = [k for k in item if k in CHECKS]
        others = [k for k in item if k not in CHECKS and k not in common]
        if not checks:
            if others:
                raise node.error(f"{path}.{others[0]}", f"unknown check '{others[0]}' (one of "
                                 f"{', '.join(CHECKS)}){did_you_mean(others[0], CHECKS)}")
            raise node.error(path, f"requirement has no check (one of {', '.join(CHECKS)})")
        if len(checks) > 1:
            raise node.error(f"{path}.{checks[1]}", f"one check per requirement, got "
                             f"{' and '.join(checks)}")
        rid = item.get("id")
        if isinstance(rid, str):
            if rid in seen:
                raise node.error(f"{path}.id", f"duplicate requirement id '{rid}' (first at "
                                 f"line {seen[rid]})")
            seen[rid] = node.line(f"{path}.id")
