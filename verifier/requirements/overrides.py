"""A vehicle from a requirement file's ``vehicle:`` (a vehicle file, or overrides of the
nominal vehicle file by section), with the file's lines in its errors."""

from __future__ import annotations

import copy

from ..errors import InputError
from ..yamlfile import Node


def vehicle_from_overrides(vehicle, node: Node | None = None):
    """A :class:`verifier.vehicle.Vehicle` from a path or an override mapping of the nominal
    vehicle file (sections as in ``verifier/data/vehicle.yaml``)."""
    from ..vehicle import builtin_vehicle_document, load_vehicle, vehicle_from_node
    if vehicle is None:
        return load_vehicle()
    if isinstance(vehicle, str):
        return load_vehicle(vehicle)
    # the shipped file parsed once per process (a campaign sample varying the vehicle
    # re-read it each time: ~25 ms); merged into a copy
    merged = copy.deepcopy(builtin_vehicle_document().value)
    lines = {}
    for section, entries in vehicle.items():
        if not isinstance(entries, dict) or section not in merged:
            merged[section] = entries
        else:
            merged[section].update(entries)
    if node is not None:
        lines = {k[len("vehicle."):]: v for k, v in node.lines.items() if k.startswith("vehicle.")}
        lines[""] = node.line("vehicle")
    try:
        return vehicle_from_node(Node(merged, node.file if node else "<vehicle>", lines))
    except InputError as exc:
        if node is not None:
            exc.field = f"vehicle.{exc.field}" if exc.field else "vehicle"
        raise
