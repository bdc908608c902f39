"""MCAP logs of our master as evaluation input: signals, events and status from
:func:`verifier.log.read_log`, the signal catalogue from the units the log records, and the
audit of the log's run manifest against the requirement file (:mod:`.run_audit`)."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError, ToolError
from ..log import read_log
from ..log.manifest import RunManifest
from ..units import fmi_unit_to_pint
from .loader import RequirementFile
from .recorded import RecordedRun
from .run_audit import compare_metadata
from .signals import SignalCatalog, SignalInfo, default_catalog


def read_mcap_log(path: Path, rf: RequirementFile) -> RecordedRun:
    """Read the MCAP log ``path`` for evaluating ``rf``; a truncated or damaged log is an
    :class:`InputError` (verdicts on the part before the damage would only say "the run
    ended early", and a signal lost with it would be misreported as unknown)."""
    data = read_log(path)
    if getattr(data, "truncated", False):
        ends = [float(s.t[-1]) for s in data.signals.values() if len(s.t)]
        readable = (f"; readable up to t = {max(ends):g} s" if ends else
                    "; no signal could be read")
        raise InputError("truncated or corrupt log: the file ends early or a chunk is "
                         f"damaged{readable}", file=str(path))
    catalog = SignalCatalog({n: SignalInfo(n, _pint_or_blank(s.unit), getattr(s, "type", "Real"))
                             for n, s in data.signals.items()}, origin=f"the log {path.name}")
    manifest = RunManifest.from_metadata(data.metadata)
    return RecordedRun(signals=data.signals, events=list(data.events),
                       status=str(getattr(data, "status", "ok")), catalog=catalog,
                       metadata=data.metadata, issues=compare_metadata(data.metadata, rf),
                       parameters=parameter_catalog(manifest, rf, path))


def parameter_catalog(manifest: RunManifest, rf: RequirementFile, path: Path) -> SignalCatalog:
    """Names a file's ``scenario.parameters`` may use with this log: the parameters the log
    records as set, and every parameter or input of the file's system (a parameter the run
    left at its default is not recorded)."""
    names = {n: SignalInfo(n, "", causality="parameter") for n in (manifest.parameters or {})}
    try:
        system = default_catalog(rf.system)
        names.update({n: i for n, i in system.signals.items()
                      if i.causality in ("parameter", "input")})
    except (ToolError, InputError):
        pass   # the system cannot be read here: the recorded names must do
    return SignalCatalog(names, origin=f"the parameters of the log {path.name}")


def _pint_or_blank(unit: str) -> str:
    try:
        return fmi_unit_to_pint(unit)
    except Exception:
        return unit or ""
