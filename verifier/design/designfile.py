"""Design files: a named LQG design (``verify FILE... --design DESIGN.yaml``).

A design file holds the design inputs of :class:`verifier.design.inputs.DesignInputs` with
units, under ``design:`` (the same block a requirement file's ``design:`` override takes),
and an optional ``id`` and ``description``::

    id: validated
    description: Passes the paper's requirements on Plant and PlantHiFi.
    design:
      x_max: [5 cm, 20 deg, 5 cm/s, 1 rpm]
      process_noise: [1e-10 m^2/s, 1e-4 rad^2/s, 1e-2 m^2/s^3, 1 rad^2/s^3]

Running a requirement file with a design file replaces the file's own ``design:`` block.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from ..names import did_you_mean
from ..yamlfile import load_yaml
from .inputs import design_inputs_from_mapping

_KEYS = ("id", "description", "design")


def load_design_file(path: str | Path) -> dict:
    """The raw ``design:`` mapping of a design file, checked (file:line on every error)."""
    node = load_yaml(path)
    doc = node.value
    if not isinstance(doc, dict):
        raise InputError("a design file is a mapping with a 'design:' block", file=str(path))
    for key in doc:
        if key not in _KEYS:
            raise node.error(str(key), f"unknown key '{key}'{did_you_mean(str(key), _KEYS)}; "
                                       f"known: {', '.join(_KEYS)}")
    if "design" not in doc:
        raise node.error("", "missing key 'design' (the design inputs)")
    design_inputs_from_mapping(doc["design"], node=node, path="design")
    return doc["design"]
