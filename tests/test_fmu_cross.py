"""Cross-compiled FMU binaries (win64 DLL, darwin64 universal dylib) next to the host linux64 one.

The binaries are read with small PE and Mach-O parsers written here from the formats' published
layouts (Microsoft PE/COFF specification; Apple's mach-o/loader.h and mach-o/fat.h), not with
the toolchain that produced them. Only the Scenario FMU is cross-built, to keep this fast.
"""

from __future__ import annotations

import importlib.util
import re
import struct
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from verifier.fmubuild import build_fmus
from verifier.fmubuild.compiler import PLATFORMS, resolve_platforms, universal_macho
from verifier.cli import main
from verifier.errors import InputError, ToolError

# FMI 2.0 standard, sections 2.1 (common) and 4.2 (co-simulation): the functions a
# co-simulation FMU must export, typed from the standard rather than from our headers.
FMI2_CS_FUNCTIONS = frozenset("""
    fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
    fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate
    fmi2Reset fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal
    fmi2SetInteger fmi2SetBoolean fmi2SetString fmi2GetFMUstate fmi2SetFMUstate
    fmi2FreeFMUstate fmi2SerializedFMUstateSize fmi2SerializeFMUstate fmi2DeSerializeFMUstate
    fmi2GetDirectionalDerivative fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives
    fmi2DoStep fmi2CancelStep fmi2GetStatus fmi2GetRealStatus fmi2GetIntegerStatus
    fmi2GetBooleanStatus fmi2GetStringStatus""".split())
assert len(FMI2_CS_FUNCTIONS) == 34

# DLLs every Windows 10+ has: the kernel and the Universal C Runtime (api sets / ucrtbase).
# A MinGW runtime DLL (libgcc_s_seh-1.dll, libwinpthread-1.dll) would not be there.
SYSTEM_DLL = re.compile(r"(kernel32|ntdll|ucrtbase|api-ms-win-crt-[a-z0-9-]+)\.dll", re.I)

needs_zig = pytest.mark.skipif(importlib.util.find_spec("ziglang") is None,
                               reason="cross-compiling needs the ziglang package "
                                      "(pip install 'balance-verifier[cross]')")


# ---- PE/COFF ----------------------------------------------------------------------------------
def parse_pe(data: bytes) -> dict:
    """Machine, characteristics, optional-header magic, export and import tables of a PE file."""
    assert data[:2] == b"MZ"
    pe = struct.unpack_from("<I", data, 0x3C)[0]
    assert data[pe:pe + 4] == b"PE\0\0"
    machine, nsections, _, _, _, opt_size, characteristics = struct.unpack_from(
        "<HHIIIHH", data, pe + 4)
    opt = pe + 24
    magic = struct.unpack_from("<H", data, opt)[0]
    assert magic == 0x20B, "not PE32+"
    ndirs = struct.unpack_from("<I", data, opt + 108)[0]
    dirs = [struct.unpack_from("<II", data, opt + 112 + 8 * i) for i in range(ndirs)]
    sections = []
    for i in range(nsections):
        _, vsize, va, rsize, rptr = struct.unpack_from("<8sIIII", data, opt + opt_size + 40 * i)
        sections.append((va, max(vsize, rsize), rptr))

    def offset(rva):
        for va, size, rptr in sections:
            if va <= rva < va + size:
                return rva - va + rptr
        raise ValueError(f"RVA {rva:#x} outside every section")

    def cstring(rva):
        start = offset(rva)
        return data[start:data.index(b"\0", start)].decode("ascii")

    exports, dll_name = [], None
    if dirs[0][1]:  # IMAGE_DIRECTORY_ENTRY_EXPORT
        e = offset(dirs[0][0])
        name_rva, _, _, nnames, _, names_rva, _ = struct.unpack_from("<IIIIIII", data, e + 12)
        dll_name = cstring(name_rva)
        table = offset(names_rva)
        exports = [cstring(struct.unpack_from("<I", data, table + 4 * i)[0])
                   for i in range(nnames)]
    imports = []
    if dirs[1][1]:  # IMAGE_DIRECTORY_ENTRY_IMPORT: 20-byte descriptors, zero-terminated
        i = offset(dirs[1][0])
        while True:
            name_rva = struct.unpack_from("<I", data, i + 12)[0]
            if name_rva == 0:
                break
            imports.append(cstring(name_rva))
            i += 20
    return dict(machine=machine, characteristics=characteristics, dll_name=dll_name,
                exports=exports, imports=imports)


# ---- Mach-O -----------------------------------------------------------------------------------
CPU_X86_64, CPU_ARM64 = 0x01000007, 0x0100000C
MH_MAGIC_64, MH_DYLIB = 0xFEEDFACF, 6
LC_LOAD_DYLIB, LC_ID_DYLIB, LC_CODE_SIGNATURE = 0xC, 0xD, 0x1D
LC_DYLD_INFO_ONLY, LC_DYLD_EXPORTS_TRIE = 0x80000022, 0x80000033
LC_BUILD_VERSION, LC_VERSION_MIN_MACOSX = 0x32, 0x24


def _uleb128(data, i):
    value = shift = 0
    while True:
        byte = data[i]
        i += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return value, i


def _export_trie(data, base, node=0, prefix=b""):
    """Names in dyld's export trie (what dlsym finds)."""
    i = base + node
    terminal, i = _uleb128(data, i)
    names = [prefix.decode()] if terminal else []
    i += terminal
    nchildren = data[i]
    i += 1
    for _ in range(nchildren):
        end = data.index(b"\0", i)
        label, i = data[i:end], end + 1
        child, i = _uleb128(data, i)
        names += _export_trie(data, base, child, prefix + label)
    return names


def parse_macho(data: bytes) -> dict:
    """CPU, file type, exported names, install name, dependencies, load commands of a thin
    64-bit Mach-O."""
    magic, cputype, _, filetype, ncmds = struct.unpack_from("<IIIII", data, 0)
    assert magic == MH_MAGIC_64
    out = dict(cpu=cputype, filetype=filetype, exports=None, id=None, dylibs=[], commands=[])
    i = 32
    for _ in range(ncmds):
        cmd, size = struct.unpack_from("<II", data, i)
        out["commands"].append(cmd)
        if cmd in (LC_LOAD_DYLIB, LC_ID_DYLIB):
            at = i + struct.unpack_from("<I", data, i + 8)[0]
            name = data[at:data.index(b"\0", at)].decode()
            if cmd == LC_ID_DYLIB:
                out["id"] = name
            else:
                out["dylibs"].append(name)
        elif cmd in (LC_BUILD_VERSION, LC_VERSION_MIN_MACOSX):
            # macOS >= 10.14 targets carry LC_BUILD_VERSION (platform, minos, sdk), older
            # ones LC_VERSION_MIN_MACOSX (version, sdk)
            if cmd == LC_BUILD_VERSION:
                platform, minos = struct.unpack_from("<II", data, i + 8)
            else:
                platform, minos = 1, struct.unpack_from("<I", data, i + 8)[0]
            out["platform"] = platform
            out["minos"] = (minos >> 16, (minos >> 8) & 0xFF, minos & 0xFF)
        elif cmd == LC_DYLD_EXPORTS_TRIE:
            trie_off, trie_size = struct.unpack_from("<II", data, i + 8)
            out["exports"] = _export_trie(data, trie_off)
        elif cmd == LC_DYLD_INFO_ONLY:
            trie_off, trie_size = struct.unpack_from("<II", data, i + 40)
            if trie_size:
                out["exports"] = _export_trie(data, trie_off)
        i += size
    return out


def parse_fat(data: bytes) -> list[tuple[int, int, int, bytes]]:
    """(cputype, offset, align, slice) of each architecture of a universal Mach-O file."""
    magic, n = struct.unpack_from(">II", data, 0)
    assert magic == 0xCAFEBABE
    slices = []
    for k in range(n):
        cputype, _, offset, size, align = struct.unpack_from(">IIIII", data, 8 + 20 * k)
        slices.append((cputype, offset, align, data[offset:offset + size]))
    return slices


# ---- building ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def cross(tmp_path_factory):
    if importlib.util.find_spec("ziglang") is None:
        pytest.skip("cross-compiling needs the ziglang package "
                    "(pip install 'balance-verifier[cross]')")
    out = tmp_path_factory.mktemp("cross")
    path = build_fmus(out_dir=out / "a", models=["Scenario"], platforms="all")["Scenario"]
    with zipfile.ZipFile(path) as zf:
        files = {name: zf.read(name) for name in zf.namelist()}
    return path, files, out


def test_platform_lists():
    assert resolve_platforms("all") == PLATFORMS == ("linux64", "win64", "darwin64")
    assert resolve_platforms(" darwin64, linux64,darwin64 ") == ("linux64", "darwin64")
    assert resolve_platforms(["win64", "all"]) == PLATFORMS
    assert resolve_platforms(None) == ("linux64",)
    with pytest.raises(InputError, match="'win32'.*linux64, win64, darwin64 or all"):
        resolve_platforms("linux64,win32")
    with pytest.raises(InputError, match="no platform"):
        resolve_platforms("")


def test_cli_refuses_an_unknown_platform_in_one_line(tmp_path, capsys):
    assert main(["build", "--only", "Scenario", "--platforms", "linux64,macos",
                 "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--platforms" in err and "'macos'" in err
    assert not list(tmp_path.iterdir())


def test_missing_ziglang_is_a_tool_error_naming_the_extra(monkeypatch, tmp_path):
    real = importlib.util.find_spec
    monkeypatch.setattr("importlib.util.find_spec",
                        lambda name, *a: None if name == "ziglang" else real(name, *a))
    with pytest.raises(ToolError, match=r"win64.*ziglang.*pip install 'balance-verifier\[cross\]'"):
        build_fmus(out_dir=tmp_path, models=["Scenario"], platforms="linux64,win64")
    assert not list(tmp_path.iterdir())  # refused before compiling anything
    # the host platform alone needs no ziglang
    assert build_fmus(out_dir=tmp_path, models=["Scenario"], platforms="linux64")


def test_universal_macho_layout():
    """Fat header fields and page-aligned slices, for two fake thin headers."""
    thin = [struct.pack("<III", MH_MAGIC_64, cpu, 3) + bytes(n) for cpu, n in
            ((CPU_X86_64, 100), (CPU_ARM64, 20000))]
    fat = universal_macho(thin)
    slices = parse_fat(fat)
    assert [(c, o % (1 << a), a) for c, o, a, _ in slices] == [(CPU_X86_64, 0, 14),
                                                                (CPU_ARM64, 0, 14)]
    assert [s for *_, s in slices] == thin
    assert slices[1][1] >= slices[0][1] + len(thin[0])
    with pytest.raises(ToolError):
        universal_macho([b"\x7fELF" + bytes(20)])


@needs_zig
@pytest.mark.slow
def test_archive_holds_a_binary_per_platform(cross):
    _, files, _ = cross
    assert sorted(n for n in files if n.startswith("binaries/")) == [
        "binaries/darwin64/Scenario.dylib", "binaries/linux64/Scenario.so",
        "binaries/win64/Scenario.dll"]


@needs_zig
@pytest.mark.slow
def test_win64_binary_is_a_pe32plus_dll_exporting_the_cs_api(cross):
    _, files, _ = cross
    data = files["binaries/win64/Scenario.dll"]
    pe = parse_pe(data)
    assert pe["machine"] == 0x8664                 # IMAGE_FILE_MACHINE_AMD64
    assert pe["characteristics"] & 0x2000          # IMAGE_FILE_DLL
    assert pe["dll_name"] == "Scenario.dll"
    assert set(pe["exports"]) == FMI2_CS_FUNCTIONS  # all of them, nothing else
    assert pe["imports"] and all(SYSTEM_DLL.fullmatch(d) for d in pe["imports"]), pe["imports"]
    # no debug-file path of the build machine (it would differ between builds)
    assert b".pdb" not in data and b"fmu-Scenario-" not in data


@needs_zig
@pytest.mark.slow
def test_darwin64_binary_is_a_universal_dylib_exporting_the_cs_api(cross):
    _, files, _ = cross
    data = files["binaries/darwin64/Scenario.dylib"]
    slices = parse_fat(data)
    assert sorted(cpu for cpu, *_ in slices) == [CPU_X86_64, CPU_ARM64]
    for cpu, offset, align, thin in slices:
        assert align >= 12 and offset % (1 << align) == 0
        m = parse_macho(thin)
        assert m["cpu"] == cpu and m["filetype"] == MH_DYLIB
        exported = {name[1:] for name in m["exports"] if name.startswith("_fmi2")}
        assert exported == FMI2_CS_FUNCTIONS
        assert m["id"] == "@rpath/Scenario.dylib"
        assert m["dylibs"] == ["/usr/lib/libSystem.B.dylib"]
        if cpu == CPU_ARM64:  # Apple silicon loads only signed code (ad-hoc is enough)
            assert LC_CODE_SIGNATURE in m["commands"]
        # the deployment target, read from the binary's load commands (platform 1 =
        # macOS): Intel slices load from macOS 10.13, Apple silicon from 11.0 (the first
        # macOS for it) - not only on the newest macOS, zig's default
        assert m["platform"] == 1
        assert m["minos"] == ((10, 13, 0) if cpu == CPU_X86_64 else (11, 0, 0)), m["minos"]
    assert b"fmu-Scenario-" not in data


@needs_zig
@pytest.mark.slow
def test_multi_platform_fmu_validates(cross):
    path, _, _ = cross
    assert validate_fmu(str(path)) == []


@needs_zig
@pytest.mark.slow
def test_linux64_binary_of_the_multi_platform_fmu_simulates(cross):
    path, files, out = cross
    host_only = build_fmus(out_dir=out / "host", models=["Scenario"])["Scenario"]
    with zipfile.ZipFile(host_only) as zf:
        assert zf.read("binaries/linux64/Scenario.so") == files["binaries/linux64/Scenario.so"]
    r = fmpy.simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=1.0, output_interval=0.01,
                          start_values=dict(setpoint_kind=2, offset=0.1, amplitude=0.5,
                                            period=0.8, phase=0.3),
                          output=["x_ref"])
    np.testing.assert_allclose(r["x_ref"], 0.1 + 0.5 * np.sin(2 * np.pi * r["time"] / 0.8 + 0.3),
                               rtol=1e-12, atol=1e-12)
    assert len(r) == 101


@needs_zig
@pytest.mark.slow
def test_a_non_host_linux64_is_cross_compiled_and_simulates(monkeypatch, tmp_path):
    """On a Mac the linux64 binary comes from zig; pretend to be one, then load it here."""
    for module in ("verifier.fmubuild.compiler", "verifier.fmubuild.builder"):
        monkeypatch.setattr(f"{module}.host_platform", lambda: "darwin64")
    for module in ("verifier.fmubuild.compiler", "verifier.fmubuild.builder"):
        monkeypatch.setattr(f"{module}.find_compiler",
                            lambda: pytest.fail("the host compiler must not be used"))
    path = build_fmus(out_dir=tmp_path, models=["Scenario"], platforms="linux64")["Scenario"]
    with zipfile.ZipFile(path) as zf:
        assert [n for n in zf.namelist() if n.startswith("binaries/")] == [
            "binaries/linux64/Scenario.so"]
    r = fmpy.simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=1.0, output_interval=0.01,
                          start_values=dict(setpoint_kind=3, initial=0.2, ramp_start=0.4,
                                            slope=-0.5), output=["x_ref"])
    np.testing.assert_allclose(r["x_ref"], 0.2 - 0.5 * np.maximum(0.0, r["time"] - 0.4),
                               rtol=1e-12, atol=1e-12)


@needs_zig
@pytest.mark.slow
def test_multi_platform_rebuild_is_byte_identical(cross):
    path, _, out = cross
    again = build_fmus(out_dir=out / "b", models=["Scenario"], platforms="win64,darwin64,linux64")
    assert again["Scenario"].read_bytes() == path.read_bytes()


@needs_zig
@pytest.mark.slow
def test_plant_hifi_cross_binaries_use_only_the_system_runtime(tmp_path):
    """PlantHiFi's maths (exp, tanh, memcpy) links against the platform's own C runtime."""
    path = build_fmus(out_dir=tmp_path, models=["PlantHiFi"], platforms="all")["PlantHiFi"]
    with zipfile.ZipFile(path) as zf:
        dll = zf.read("binaries/win64/PlantHiFi.dll")
        dylib = zf.read("binaries/darwin64/PlantHiFi.dylib")
    pe = parse_pe(dll)
    assert set(pe["exports"]) == FMI2_CS_FUNCTIONS
    assert pe["imports"] and all(SYSTEM_DLL.fullmatch(d) for d in pe["imports"]), pe["imports"]
    for cpu, offset, align, thin in parse_fat(dylib):
        m = parse_macho(thin)
        assert m["dylibs"] == ["/usr/lib/libSystem.B.dylib"]
        assert {n[1:] for n in m["exports"] if n.startswith("_fmi2")} == FMI2_CS_FUNCTIONS
