"""Find a C compiler and build an FMU's shared library from its ``sources/`` folder.

Host binaries (the FMI 2.0 platform folder of this machine): the ``CC`` environment variable,
then ``cc``/``gcc``/``clang`` on PATH, then the ``ziglang`` package (``python -m ziglang cc``,
installable with pip). Binaries for the other platforms (:data:`PLATFORMS`) are cross-compiled
with ``zig cc``, which ships the C libraries and linkers of every target: ``win64`` as an
x86-64 DLL against the Universal C Runtime, ``darwin64`` as a universal Mach-O dylib holding
both x86-64 and arm64 (Apple silicon), ``linux64`` (when it is not the host) against glibc.

The compiler runs inside the sources folder with relative file names and without debug
information (``-s`` for zig, which would otherwise write a PDB whose absolute path the DLL
records), so no path of the build machine ends up in a binary and rebuilding the same sources
gives the same bytes.
"""

from __future__ import annotations

import importlib.util
import os
import platform
import shlex
import shutil
import struct
import subprocess
import sys
from pathlib import Path

from ..errors import InputError, ToolError

CFLAGS = ("-O2", "-fPIC", "-shared", "-std=c99", "-fvisibility=hidden", "-Wall")
LDLIBS = ("-lm",)

#: FMI 2.0 platform folder -> (zig targets, shared-library suffix). darwin64 has one target per
#: Mac architecture; their libraries are merged into one universal binary.
CROSS_TARGETS = {
    "linux64": (("x86_64-linux-gnu",), ".so"),
    "win64": (("x86_64-windows-gnu",), ".dll"),
    # explicit deployment targets (zig's default is the newest macOS, so a dylib would load
    # only there): macOS 10.13 on Intel, 11.0 - the first release - on Apple silicon
    "darwin64": (("x86_64-macos.10.13", "aarch64-macos.11.0"), ".dylib"),
}
#: oldest macOS each darwin64 slice loads on (LC_BUILD_VERSION minos), by zig target
MACOS_MINIMUM = {"x86_64-macos.10.13": (10, 13), "aarch64-macos.11.0": (11, 0)}
PLATFORMS = tuple(CROSS_TARGETS)
#: ``-s``: no debug information, hence no PDB path in the DLL (see also :func:`target_flags`)
CROSS_CFLAGS = ("-O2", "-shared", "-std=c99", "-fvisibility=hidden", "-Wall", "-s")
CROSS_INSTALL = "pip install 'balance-verifier[cross]'"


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


def host_platform() -> str:
    """FMI 2.0 platform folder the system compiler builds for (``linux64`` on this project's
    machines)."""
    return platform_folder()[0]


def resolve_platforms(platforms=None, *, field: str = "platforms") -> tuple[str, ...]:
    """Platform folders to build, in :data:`PLATFORMS` order, without repeats.

    ``platforms`` is ``None`` (the host only), a comma-separated string or an iterable of
    names; ``"all"`` stands for every platform in :data:`PLATFORMS`.
    """
    if platforms is None:
        return (host_platform(),)
    items = platforms.split(",") if isinstance(platforms, str) else list(platforms)
    wanted = set()
    for item in items:
        name = str(item).strip()
        if not name:
            continue   # "linux64," or an empty option value
        if name == "all":
            wanted.update(PLATFORMS)
        elif name in CROSS_TARGETS:
            wanted.add(name)
        else:
            raise InputError(f"unknown platform {name!r}; expected a comma-separated list of "
                             f"{', '.join(PLATFORMS)} or all", field=field)
    if not wanted:
        raise InputError(f"no platform given; expected {', '.join(PLATFORMS)} or all",
                         field=field)
    return tuple(p for p in PLATFORMS if p in wanted)


def zig_compiler(platform_name: str) -> list[str]:
    """``zig cc`` of the ``ziglang`` package; ToolError naming the package when it is missing."""
    if importlib.util.find_spec("ziglang") is None:
        raise ToolError(f"building the {platform_name} binaries needs the Python package "
                        f"ziglang (a C cross-compiler); install it with `{CROSS_INSTALL}`")
    return [sys.executable, "-m", "ziglang", "cc"]


def target_flags(target: str, name: str) -> tuple[str, ...]:
    """Flags of one zig target besides :data:`CROSS_CFLAGS`."""
    if "windows" in target:
        return ()   # DLL code is position independent anyway; FMI2_Export is dllexport here
    if "macos" in target:
        # the install name would otherwise be the relative output path of the build folder
        return ("-fPIC", f"-Wl,-install_name,@rpath/{name}")
    return ("-fPIC",)


def universal_macho(slices: list[bytes]) -> bytes:
    """One universal ("fat") Mach-O file holding ``slices`` (thin 64-bit Mach-O files).

    Layout of Apple's ``lipo``: a big-endian ``fat_header`` and one ``fat_arch`` per slice
    (CPU type and subtype copied from the slice), each slice at an offset aligned to 2^14 bytes,
    the page size of arm64 (a multiple of the 4 KiB x86-64 page), so dyld can map it.
    """
    align = 14
    out = bytearray(struct.pack(">II", 0xCAFEBABE, len(slices)))
    offset = len(out) + 20 * len(slices)
    starts = []
    for data in slices:
        magic, cputype, cpusubtype = struct.unpack_from("<III", data, 0)
        if magic != 0xFEEDFACF:
            raise ToolError("the zig linker did not produce a 64-bit Mach-O library")
        start = -(-offset >> align) << align   # round up to the alignment
        starts.append(start)
        out += struct.pack(">IIIII", cputype, cpusubtype, start, len(data), align)
        offset = start + len(data)
    for start, data in zip(starts, slices):
        out += bytes(start - len(out)) + data
    return bytes(out)


def compile_for_platform(sources_dir: Path, sources: list[str], identifier: str,
                         platform_name: str,
                         compiler: list[str] | None = None) -> tuple[bytes, str, str]:
    """Shared library of ``sources`` for FMI 2.0 platform folder ``platform_name``.

    The host platform uses ``compiler`` (default :func:`find_compiler`), the others
    ``zig cc`` (:func:`zig_compiler`). Returns the library bytes, its file name
    (``identifier`` + suffix) and the compiler's diagnostics (empty when clean).
    """
    if platform_name not in CROSS_TARGETS:
        raise InputError(f"unknown platform {platform_name!r}; expected one of "
                         f"{', '.join(PLATFORMS)}", field="platforms")
    targets, suffix = CROSS_TARGETS[platform_name]
    name = identifier + suffix
    if platform_name == host_platform():
        library, diagnostics = compile_shared_library(sources_dir, sources, name, compiler)
        return library.read_bytes(), name, diagnostics
    zig = zig_compiler(platform_name)
    slices, notes = [], []
    for target in targets:
        # one folder per target, so the library keeps its plain name (the DLL records it as
        # its export name) and zig's side files (the import .lib) stay apart
        out_dir = sources_dir.parent / f"zig-{target}"
        out_dir.mkdir(exist_ok=True)
        out = Path("..") / out_dir.name / name
        cmd = [*zig, "-target", target, *CROSS_CFLAGS, *target_flags(target, name), "-I.",
               *sources, "-o", str(out), *LDLIBS]
        diagnostics = _run(cmd, sources_dir, "zig cc", f"{name} for {target}")
        if diagnostics:
            notes.append(f"[{target}] {diagnostics}")
        slices.append((out_dir / name).read_bytes())
    data = universal_macho(slices) if len(slices) > 1 else slices[0]
    return data, name, "\n".join(notes)


def compile_shared_library(sources_dir: Path, sources: list[str], output_name: str,
                           compiler: list[str] | None = None) -> tuple[Path, str]:
    """Compile ``sources`` (names inside ``sources_dir``) into ``sources_dir/../output_name``.

    Returns the library path and the compiler's diagnostics (warnings; empty when clean).
    """
    argv = list(compiler or find_compiler())
    out = Path("..") / output_name
    cmd = [*argv, *CFLAGS, "-I.", *sources, "-o", str(out), *LDLIBS]
    diagnostics = _run(cmd, sources_dir, f"the C compiler {argv[0]!r}", output_name)
    return (sources_dir / out).resolve(), diagnostics


def _run(cmd: list[str], cwd: Path, tool: str, what: str) -> str:
    """Run one compiler command; a failure is a ToolError with the command and its output.
    Returns the compiler's diagnostics (warnings; empty when clean)."""
    try:
        proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    except OSError as exc:
        raise ToolError(f"could not run {tool}: {exc}") from None
    if proc.returncode != 0:
        raise ToolError(f"compiling {what} failed ({' '.join(cmd)}):\n{proc.stderr.strip()}")
    return proc.stderr.strip()
