"""Report an FMU that crashes the process (SIGSEGV, SIGBUS, abort) by component and call.

While at least one FMU is loaded a small C handler (``verifier/crash.c``) is installed: on a fatal
signal it walks the crashing stack, finds the frames inside a registered FMU library and
prints ``error: component 'plant': its FMU (Plant.so) crashed with SIGSEGV ... in
fmi2DoStep``, renames the open log's ``.partial`` into place (its complete chunks stay
readable, the reader reports it truncated) and exits with code 2. It needs nothing from the
stepping loop, so the Python loop and a compiled kernel are covered alike. The temporary
folder of the crashed run is removed by the next run (:mod:`verifier.tempdirs`).

The handler is compiled once per source and compiler into the cache folder; without a
compiler, or on Windows, there is no crash report (the FMUs need a compiler anyway).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from .cachedir import cache_root

SOURCE = Path(__file__).with_name("crash.c")
_LIB: list = []


def _library():
    if _LIB:
        return _LIB[0]
    _LIB.append(None)
    if sys.platform.startswith("win"):
        return None
    try:
        from .fmubuild.compiler import find_compiler

        cc = find_compiler()
        src = SOURCE.read_bytes()
        key = hashlib.sha256(src + " ".join(cc).encode()).hexdigest()[:16]
        path = cache_root() / f"crash-{key}.so"
        if not path.exists():
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".so")
            os.close(fd)
            subprocess.run([*cc, "-O2", "-fPIC", "-shared", "-std=c99", "-o", tmp, str(SOURCE),
                            "-ldl"], check=True, capture_output=True, timeout=120)
            os.replace(tmp, path)   # atomic: concurrent processes never load half a file
        lib = ctypes.CDLL(str(path))
        lib.vc_register.argtypes = [ctypes.c_char_p, ctypes.c_char_p]
        lib.vc_unregister.argtypes = [ctypes.c_int]
        lib.vc_set_log.argtypes = [ctypes.c_char_p, ctypes.c_char_p]
        _LIB[0] = lib
    except Exception:   # no compiler, a failed build: run without crash reports
        _LIB[0] = None
    return _LIB[0]


def register(component: str, library_folder: str | Path) -> int:
    """Watch the FMU of ``component`` unpacked under ``library_folder``; returns a slot for
    :func:`unregister` (-1 when crash reports are unavailable)."""
    lib = _library()
    if lib is None:
        return -1
    prefix = os.path.realpath(str(library_folder)).rstrip("/") + "/"
    slot = lib.vc_register(component.encode(), prefix.encode())
    if slot >= 0:
        lib.vc_install()
    return slot


def unregister(slot: int) -> None:
    """Stops watching the FMU of ``slot`` (from :func:`register`; -1 is ignored); with no FMU
    left the previous signal handlers are restored."""
    lib = _LIB[0] if _LIB else None
    if lib is None or slot < 0:
        return
    if lib.vc_unregister(slot) == 0:
        lib.vc_uninstall()   # no FMU loaded: the previous handlers (faulthandler...) again


def set_log(partial: str | Path | None, final: str | Path | None = None) -> None:
    """The log a crash renames into place (``None``: no open log)."""
    lib = _LIB[0] if _LIB else None
    if lib is None:
        return
    if partial is None:
        lib.vc_set_log(None, None)
    else:
        lib.vc_set_log(os.fsencode(os.path.abspath(partial)), os.fsencode(os.path.abspath(final)))
