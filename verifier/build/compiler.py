"""Find a C compiler and build an FMU's shared library from its ``sources/`` folder.

Order: the ``CC`` environment variable, then ``cc``/``gcc``/``clang`` on PATH, then the
``ziglang`` package (``python -m ziglang cc``, installable with pip). The compiler runs inside
the sources folder with relative file names and without debug information, so no absolute path
ends up in the binary and rebuilding the same sources gives the same bytes.
"""

from __future__ import annotations

import importlib.util
import os
import platform
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from ..errors import ToolError

CFLAGS = ("-O2", "-fPIC", "-shared", "-std=c99", "-fvisibility=hidden", "-Wall")
LDLIBS = ("-lm",)


def find_compiler() -> list[str]:
    """Command (argv prefix) of the C compiler to use; ToolError if there is none."""
    cc = os.environ.get("CC", "").strip()
    if cc:
        argv = shlex.split(cc)
        if not shutil.which(argv[0]):
            raise ToolError(f"the C compiler named by CC ({cc!r}) was not found")
        return argv
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return [name]
    if importlib.util.find_spec("ziglang") is not None:
        return [sys.executable, "-m", "ziglang", "cc"]
    raise ToolError("no C compiler found to build the FMUs: install gcc or clang, set CC, "
                    "or `pip install ziglang`")


def platform_folder() -> tuple[str, str]:
    """FMI 2.0 binaries folder and shared-library suffix of this machine."""
    bits = "64" if sys.maxsize > 2 ** 32 else "32"
    system = platform.system()
    if system == "Linux":
        return f"linux{bits}", ".so"
    if system == "Darwin":
        return f"darwin{bits}", ".dylib"
    if system == "Windows":
        return f"win{bits}", ".dll"
    raise ToolError(f"unsupported platform for FMU binaries: {system}")


def compile_shared_library(sources_dir: Path, sources: list[str], output_name: str,
                           compiler: list[str] | None = None) -> tuple[Path, str]:
    """Compile ``sources`` (names inside ``sources_dir``) into ``sources_dir/../output_name``.

    Returns the library path and the compiler's diagnostics (warnings; empty when clean).
    """
    argv = list(compiler or find_compiler())
    out = Path("..") / output_name
    cmd = [*argv, *CFLAGS, "-I.", *sources, "-o", str(out), *LDLIBS]
    try:
        proc = subprocess.run(cmd, cwd=sources_dir, capture_output=True, text=True)
    except OSError as exc:
        raise ToolError(f"could not run the C compiler {argv[0]!r}: {exc}") from None
    if proc.returncode != 0:
        raise ToolError(f"compiling {output_name} failed ({' '.join(cmd)}):\n"
                        f"{proc.stderr.strip()}")
    return (sources_dir / out).resolve(), proc.stderr.strip()
