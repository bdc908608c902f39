"""Loaded FMU instances kept between the runs of one process (campaign, sweep and search
workers), reset instead of re-created.

A run reads its SSP, unpacks every FMU, reads its model description, loads its library and
instantiates it: about 55 ms of CPU, a third of a 30 s campaign sample. Inside
:func:`reusing` (each run task, :func:`verifier.requirements.tasks.run_task`),
:func:`verifier.master.simulate` takes the system and its instances from here instead:

- keyed by the SSP's content hash (SHA-256 of the package, which holds the system structure
  and every FMU), so another or a rebuilt system never meets an instance of the old one;
  the parsed system is kept with it (each run gets its own copy of its warnings);
- an instance comes back after its run only if nothing went wrong with it: the run
  returned (an exception discards every instance of the run), no event names it as failing
  or ending the simulation (``error``, ``discard``, ``fatal``, ``terminated``), no call
  outside the loop returned more than fmi2Warning, and ``fmi2Reset`` and the start values
  set again return fmi2OK (:meth:`verifier.master.fmu.FMUInstance.reset`). Anything else is
  freed and the next run loads a new instance: an instance in an error state is never reset;
- an FMU that declares ``canBeInstantiatedOnlyOncePerProcess`` is never kept;
- by default only FMUs built by this package (``generationTool``
  :data:`~verifier.fmubuild.identity.GENERATION_TOOL`) are kept: their ``fmi2Reset`` is
  known to restore every state, value and the noise generator (tests/test_fmu_reuse.py),
  while many exported FMUs reset incompletely, and a sample's result would then depend on
  what its worker ran before. ``VERIFIER_REUSE_FMUS=all`` keeps every FMU (for FMUs you
  know reset correctly);
- each thread keeps its own systems, at most :data:`MAX_SYSTEMS` (the least recently used
  is freed), so threads running samples at once never share an instance; the
  unpacked files live in a run folder of this process (``verifier.tempdirs``), removed when
  the entry goes and at exit (a killed process's folder is removed by the next run).

``VERIFIER_REUSE_FMUS=0`` turns reuse off (every run loads new instances, as outside
:func:`reusing`), ``all`` extends it to every FMU; for this package's FMUs results are
byte-identical either way (tests/test_fmu_reuse.py).
"""

from __future__ import annotations

import atexit
import contextlib
import contextvars
import os
import shutil
import threading
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..fmubuild.identity import GENERATION_TOOL
from ..tempdirs import run_dir
from .fmu import FMUInstance, sha256
from .status import FmiStatus

#: environment variable: ``0`` turns instance reuse off, ``all`` extends it to every FMU
REUSE_ENV = "VERIFIER_REUSE_FMUS"
#: systems (SSP contents) whose instances are kept per thread (each thread keeps its own)
MAX_SYSTEMS = 4
#: event kinds that name a component which failed or ended the simulation
_FAILED_KINDS = frozenset({"error", "discard", "fatal", "terminated"})

_REUSING = contextvars.ContextVar("verifier_reuse_fmus", default=False)
_LOCK = threading.Lock()


@dataclass
class _Entry:
    """One system: its parsed structure, its folder and its idle instances by component."""

    folder: Path
    system: object
    idle: dict[str, list[FMUInstance]] = field(default_factory=dict)
    made: int = 0          #: instances created (names their unpack folders)


@dataclass
class Lease:
    """What one run took from the pool: give it back with :func:`release`."""

    key: str
    system: object
    instances: dict[str, FMUInstance] = field(default_factory=dict)


#: thread -> its kept systems. Each thread keeps its own (a worker of a cluster started with
#: several threads per worker runs several samples at once): an entry, its instances and its
#: folder are then only ever used, evicted and removed by the thread that made them.
_BY_THREAD: "dict[int, OrderedDict[str, _Entry]]" = {}


def _entries() -> "OrderedDict[str, _Entry]":
    """This thread's kept systems (under :data:`_LOCK`)."""
    return _BY_THREAD.setdefault(threading.get_ident(), OrderedDict())


def _of_ended_threads() -> list[_Entry]:
    """The kept systems of threads that have ended, removed from the pool (under
    :data:`_LOCK`): a thread pool that replaces its threads leaves no instances behind."""
    alive = {t.ident for t in threading.enumerate()}
    return [e for ident in [i for i in _BY_THREAD if i not in alive]
            for e in _BY_THREAD.pop(ident).values()]


def _take_all() -> list[_Entry]:
    """Every thread's kept systems, removed from the pool (under :data:`_LOCK`)."""
    entries = [e for mine in _BY_THREAD.values() for e in mine.values()]
    _BY_THREAD.clear()
    return entries


@contextlib.contextmanager
def reusing():
    """Runs of :func:`verifier.master.simulate` inside the block reuse kept instances
    (unless ``VERIFIER_REUSE_FMUS=0``)."""
    token = _REUSING.set(True)
    try:
        yield
    finally:
        _REUSING.reset(token)


def enabled() -> bool:
    """Whether a run started now reuses instances."""
    return _REUSING.get() and os.environ.get(REUSE_ENV, "").strip() != "0"


def acquire(ssp_path: Path, read) -> Lease | None:
    """The lease of a run on the SSP at ``ssp_path``: the system (``read(folder)`` parses it
    into ``folder`` the first time), or None when reuse is off or the SSP is a folder."""
    if not enabled() or not ssp_path.is_file():
        return None
    key = sha256(ssp_path)
    with _LOCK:
        entry = _entries().get(key)
        if entry is not None:
            _entries().move_to_end(key)
    if entry is None:
        folder = run_dir()
        try:
            system = read(folder / "ssp")
        except BaseException:
            shutil.rmtree(folder, ignore_errors=True)
            raise
        entry = _Entry(folder, system)
        with _LOCK:
            evicted = _of_ended_threads()
            mine = _entries()
            mine[key] = entry
            evicted += [mine.popitem(last=False)[1] for _ in
                        range(max(0, len(mine) - MAX_SYSTEMS))]
        for old in evicted:
            _drop(old)
    system = entry.system
    return Lease(key, replace(system, warnings=list(system.warnings)))


def instances(lease: Lease) -> dict[str, FMUInstance]:
    """Component -> instance for the lease's run: a kept one (loaded, reset) where there is
    one, else a new one (model description read and checked, not loaded)."""
    with _LOCK:
        entry = _entries().get(lease.key)
        for name in lease.system.components:
            idle = entry.idle.get(name) if entry is not None else None
            if idle:
                lease.instances[name] = idle.pop()
    for name, comp in lease.system.components.items():
        if name not in lease.instances:
            if entry is None:   # evicted since acquire (more systems than kept): back in
                entry = _Entry(run_dir(), lease.system)
                with _LOCK:
                    _entries()[lease.key] = entry
            entry.made += 1
            lease.instances[name] = FMUInstance(
                name, comp.fmu_path, where=comp.where,
                unzip_dir=entry.folder / f"fmu-{entry.made}")
    # in the system's order, as new instances are (the log's metadata lists them so)
    lease.instances = {name: lease.instances[name] for name in lease.system.components}
    return dict(lease.instances)


def release(lease: Lease | None, values: dict | None, result) -> None:
    """Give back the lease's instances after the run: ``values`` (component -> {variable:
    value}) what the run set, ``result`` its RunResult, or None when it raised. Each
    instance is kept (reset) or freed by the rules in the module docstring."""
    if lease is None:
        return
    failed = {ev.component for ev in (result.events if result is not None else ())
              if str(ev.kind) in _FAILED_KINDS}
    keep: dict[str, FMUInstance] = {}
    for name, inst in lease.instances.items():
        ok = (result is not None and name not in failed
              and inst.worst_status <= FmiStatus.WARNING
              and not inst.cs.canBeInstantiatedOnlyOncePerProcess
              and _resets_known(inst)
              and inst.reset((values or {}).get(name, {}).keys()))
        if ok:
            keep[name] = inst
        else:
            _free(inst)
    with _LOCK:
        entry = _entries().get(lease.key)
        if entry is not None:
            for name, inst in keep.items():
                entry.idle.setdefault(name, []).append(inst)
            keep = {}
    for inst in keep.values():   # the entry was evicted during the run
        _free(inst)
    lease.instances.clear()


def clear() -> None:
    """Free every kept instance and remove the folders (at exit, and for tests)."""
    with _LOCK:
        entries = _take_all()
    for entry in entries:
        _drop(entry)


def kept() -> dict[str, list[FMUInstance]]:
    """Component -> idle instances over every kept system (tests)."""
    out: dict[str, list[FMUInstance]] = {}
    with _LOCK:
        for entry in (e for mine in _BY_THREAD.values() for e in mine.values()):
            for name, insts in entry.idle.items():
                if insts:
                    out.setdefault(name, []).extend(insts)
    return out


def _resets_known(inst: FMUInstance) -> bool:
    """Whether ``inst`` may be reset for another run: one of this package's FMUs, or any
    with ``VERIFIER_REUSE_FMUS=all``."""
    return (inst.md.generationTool == GENERATION_TOOL
            or os.environ.get(REUSE_ENV, "").strip().lower() == "all")


def _free(inst: FMUInstance) -> None:
    inst.free()
    if inst._unzip_root is not None:
        shutil.rmtree(inst._unzip_root, ignore_errors=True)


def _drop(entry: _Entry) -> None:
    for insts in entry.idle.values():
        for inst in insts:
            inst.free()
    entry.idle.clear()
    shutil.rmtree(entry.folder, ignore_errors=True)


@atexit.register
def _at_exit() -> None:
    # the libraries stay loaded (unloading at interpreter exit can run a library's
    # destructors in a half-torn-down process); only the files go
    with _LOCK:
        entries = _take_all()
    for entry in entries:
        shutil.rmtree(entry.folder, ignore_errors=True)
