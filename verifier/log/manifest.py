"""The run manifest: what a log says its run was, written by the master and read back by
the audit of a recorded run (:mod:`verifier.requirements.audit`).

One typed record, :class:`RunManifest`, with a schema version (:data:`MANIFEST_VERSION`).
In the MCAP file it is kept as the metadata records the logs have always had, so tools that
read them (Foxglove, the ``mcap`` CLI, older versions of this tool) still do:

- ``run``: ``manifest_version``, the scheme, the component order and the cut connections,
  ``step_s``, ``start_s``, ``stop_s`` [s], ``steps``, the seed and the SSP's file name;
- ``scenario``: the scenario file's name, its ``text`` and the ``parsed`` scenario (JSON);
- ``sha256``: the SHA-256 of each FMU by instance name, and of the SSP (``ssp``);
- ``versions``: the tool's version, Python's, the platform and the libraries';
- ``parameters``: every FMU parameter value the master set, ``component.variable`` ->
  ``repr`` of the value in the FMU's unit.

:meth:`RunManifest.from_metadata` reads the records back by name and key. A log without
``manifest_version`` was written before the manifest had one (or by another tool in the
same layout): its records are read the same way, and a field the log lacks is ``None``, so
the audit says what it cannot check instead of guessing.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from .writer import META_PARAMETERS as PARAMETERS
from .writer import META_RUN as RUN
from .writer import META_SCENARIO as SCENARIO
from .writer import META_SHA256 as SHA256
from .writer import META_VERSIONS as VERSIONS

#: schema version of the manifest (the ``manifest_version`` of the ``run`` record)
MANIFEST_VERSION = 1

#: run record key -> (manifest field, how the record's text is read)
_RUN_FIELDS = {"step_s": ("step_s", float), "start_s": ("start_s", float),
               "stop_s": ("stop_s", float), "steps": ("steps", int),
               "scheme": ("scheme", str), "seed": ("seed", int)}


@dataclass(frozen=True)
class RunManifest:
    """What a run was. Times in seconds; ``parameters`` as the log keeps them (``repr`` of
    each value the master set, in the FMU's unit)."""

    scheme: str | None = None
    step_s: float | None = None
    start_s: float | None = None
    stop_s: float | None = None
    steps: int | None = None
    seed: int | None = None
    order: tuple[str, ...] = ()
    cut: tuple[tuple[str, str], ...] = ()
    ssp: str = ""
    scenario_file: str = ""
    #: the scenario file's text (``None``: the log records no scenario text)
    scenario_text: str | None = None
    #: the parsed scenario (a JSON object)
    scenario_parsed: dict | None = None
    sha256: dict[str, str] = field(default_factory=dict)
    versions: dict[str, str] = field(default_factory=dict)
    #: ``None``: the log records no parameter values
    parameters: dict[str, str] | None = None
    #: ``MANIFEST_VERSION`` of the writer; ``None``: a log written before the version
    version: int | None = MANIFEST_VERSION
    #: whether the log has a ``run`` record at all
    has_run: bool = True
    #: run record fields present but unreadable: field -> the text found
    unreadable: dict[str, str] = field(default_factory=dict)

    def records(self) -> list[tuple[str, dict[str, str]]]:
        """The metadata records of the manifest, in the order the log holds them."""
        run = {"status": "started", "manifest_version": str(self.version),
               "scheme": self.scheme or "", "order": ",".join(self.order),
               "cut": ",".join(f"{a}->{b}" for a, b in self.cut),
               "step_s": repr(self.step_s), "start_s": repr(self.start_s),
               "stop_s": repr(self.stop_s), "steps": str(self.steps),
               # the file name only: a path would differ between machines and temp folders;
               # the content is identified by its SHA-256 in the sha256 record
               "seed": str(self.seed), "ssp": self.ssp,
               "time_grid": "t_k = start + k * step; "
                            "log_time = zero_ns (time record) + round(t_k * 1e9) ns"}
        scenario = {"file": self.scenario_file, "text": self.scenario_text or "",
                    "parsed": json.dumps(self.scenario_parsed or {}, sort_keys=True)}
        return [(RUN, run), (SCENARIO, scenario), (SHA256, dict(self.sha256)),
                (VERSIONS, dict(self.versions)), (PARAMETERS, dict(self.parameters or {}))]

    @classmethod
    def from_metadata(cls, metadata: dict[str, dict[str, str]]) -> "RunManifest":
        """The manifest of a log's metadata records (name -> {key: text})."""
        run = metadata.get(RUN) or {}
        values: dict[str, Any] = {}
        unreadable: dict[str, str] = {}
        for key, (name, read) in _RUN_FIELDS.items():
            if key not in run:
                continue
            try:
                values[name] = read(run[key])
            except ValueError:
                unreadable[name] = run[key]
        try:
            version = int(run["manifest_version"]) if "manifest_version" in run else None
        except ValueError:
            version = None
        scenario = metadata.get(SCENARIO) or {}
        text = scenario.get("text")
        try:
            parsed = json.loads(scenario["parsed"]) if "parsed" in scenario else None
        except ValueError:
            parsed = None
        cut = tuple(tuple(c.split("->", 1)) for c in (run.get("cut") or "").split(",")
                    if "->" in c)
        return cls(**values, order=tuple(o for o in (run.get("order") or "").split(",") if o),
                   cut=cut, ssp=run.get("ssp", ""), scenario_file=scenario.get("file", ""),
                   scenario_text=text if text else None, scenario_parsed=parsed,
                   sha256=dict(metadata.get(SHA256) or {}),
                   versions=dict(metadata.get(VERSIONS) or {}),
                   parameters=None if PARAMETERS not in metadata
                   else dict(metadata[PARAMETERS]),
                   version=version, has_run=bool(run), unreadable=unreadable)

    @property
    def components(self) -> list[str]:
        """The FMU instances the log identifies by SHA-256 (the SSP left out)."""
        return [c for c in self.sha256 if c != "ssp"]
