"""Hostile SSP packages (zip-slip): an entry or component name that would resolve outside the
extraction folder, an absolute name, a symbolic link, a device instead of a file. Each is
refused with one located line and exit 2, and - the point of it - nothing is written outside
the folders the tool owns, not even when the run is refused afterwards."""

from __future__ import annotations

import os
import stat
import zipfile
from pathlib import Path

import pytest

from test_master_toyfmu import project_ssp
from verifier.cli import main
from verifier.errors import InputError
from verifier.system import read_ssp

SSD = "SystemStructure.ssd"


def _entries(ssp: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(ssp) as zf:
        return {n: zf.read(n) for n in zf.namelist()}


def _write(path: Path, entries: dict[str, bytes], links: dict[str, str] = ()) -> Path:
    with zipfile.ZipFile(path, "w") as zf:
        for name, data in entries.items():
            info = zipfile.ZipInfo(name)   # ZipInfo keeps the name as given (zf.write cleans it)
            zf.writestr(info, data)
        for name, target in dict(links).items():
            info = zipfile.ZipInfo(name)
            info.external_attr = (stat.S_IFLNK | 0o777) << 16
            zf.writestr(info, target)
    return path


def _retarget(entries: dict[str, bytes], old: str, new: str, *, component=None) -> dict:
    """Move member ``old`` to name ``new`` and point the SSD's source at it."""
    out = dict(entries)
    out[new] = out.pop(old)
    ssd = out[SSD].decode()
    assert f'source="{old}"' in ssd
    out[SSD] = ssd.replace(f'source="{old}"', f'source="{new}"').encode()
    return out


@pytest.fixture()
def victim(tmp_path):
    """A file an attacker would like to overwrite, next to the work folders."""
    path = tmp_path / "victim.sh"
    path.write_text("#!/bin/sh\necho original\n")
    return path


def _refused(ssp: Path, tmp_path: Path, fragment: str) -> InputError:
    work = tmp_path / "work"
    with pytest.raises(InputError) as info:
        read_ssp(ssp, work)
    assert fragment in str(info.value), str(info.value)
    assert str(ssp) in str(info.value)
    return info.value


def _nothing_new_outside(tmp_path: Path, before: set[Path]):
    after = {p for p in tmp_path.rglob("*") if "work" not in p.relative_to(tmp_path).parts}
    assert after == before, sorted(map(str, after - before))


def _snapshot(tmp_path):
    return {p for p in tmp_path.rglob("*") if "work" not in p.relative_to(tmp_path).parts}


def test_dotdot_entry_is_refused_and_writes_nothing(tmp_path, victim):
    entries = _entries(project_ssp())
    evil = _retarget(entries, "resources/Plant.fmu", "../../victim.sh")
    ssp = _write(tmp_path / "evil.ssp", evil)
    before = _snapshot(tmp_path)
    _refused(ssp, tmp_path, "package entry '../../victim.sh' refused: '..'")
    assert victim.read_text() == "#!/bin/sh\necho original\n"
    _nothing_new_outside(tmp_path, before)


def test_unreferenced_dotdot_entry_refuses_the_package(tmp_path):
    entries = _entries(project_ssp())
    entries["resources/../../x"] = b"x"
    _refused(_write(tmp_path / "evil.ssp", entries), tmp_path, "'resources/../../x' refused")


def test_absolute_entry_is_refused(tmp_path, victim):
    entries = _entries(project_ssp())
    evil = _retarget(entries, "resources/Plant.fmu", str(victim))
    ssp = _write(tmp_path / "evil.ssp", evil)
    _refused(ssp, tmp_path, "absolute name")
    assert victim.read_text().endswith("original\n")
    for name in ("C:/x.fmu", "a\\..\\..\\x.fmu", "a/./b"):
        entries2 = dict(entries)
        entries2[name] = b"x"
        _refused(_write(tmp_path / "e2.ssp", entries2), tmp_path, "refused")


def test_symlink_entry_is_refused(tmp_path, victim):
    entries = _entries(project_ssp())
    ssp = _write(tmp_path / "evil.ssp", entries, links={"resources/link.fmu": str(victim)})
    _refused(ssp, tmp_path, "'resources/link.fmu' refused: symbolic link")


@pytest.mark.parametrize("name", ["../x", "..", "a/b", "a\\b"])
def test_component_name_leaving_its_folder_is_refused_before_any_write(tmp_path, name):
    entries = _entries(project_ssp())
    ssd = entries[SSD].decode()
    # the last component gets the hostile name: the earlier ones are extracted first
    assert 'name="controller"' in ssd
    entries[SSD] = ssd.replace('name="controller"', f'name="{name}"', 1).encode()
    ssp = _write(tmp_path / "evil.ssp", entries)
    before = _snapshot(tmp_path)
    err = _refused(ssp, tmp_path, "component name")
    assert err.line and err.line > 1
    _nothing_new_outside(tmp_path, before)


def test_directory_package_with_a_symlink_is_refused(tmp_path, victim):
    pkg = tmp_path / "pkg"
    for name, data in _entries(project_ssp()).items():
        (pkg / name).parent.mkdir(parents=True, exist_ok=True)
        (pkg / name).write_bytes(data)
    assert read_ssp(pkg, tmp_path / "work").components   # valid as a folder
    os.symlink(victim, pkg / "resources" / "extra.ssv")
    _refused(pkg, tmp_path, "'resources/extra.ssv' refused: symbolic link")


def test_device_is_refused_without_reading_it(tmp_path):
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero")
    _refused(Path("/dev/zero"), tmp_path, "not a regular file")


def test_existing_link_in_the_extraction_folder_is_not_followed(tmp_path, victim):
    work = tmp_path / "work"
    (work / "resources" / "plant").mkdir(parents=True)
    os.symlink(victim, work / "resources" / "plant" / "Plant.fmu")
    with pytest.raises(InputError, match="resolves outside|cannot extract"):
        read_ssp(project_ssp(), work)
    assert victim.read_text().endswith("original\n")


def test_requirement_system_zip_slip_exits_2_and_keeps_the_victim(tmp_path, victim, capsys):
    entries = _entries(project_ssp())
    _write(tmp_path / "evil.ssp", _retarget(entries, "resources/Plant.fmu", "../../victim.sh"))
    req = tmp_path / "req.yaml"
    req.write_text("id: r\ntitle: t\nsystem: evil.ssp\nscenario:\n  duration: 1 s\n"
                   "requirements:\n  - id: up\n    text: t\n    no_event: {signal: plant.fallen}\n")
    rc = main([str(req), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "refused" in err and "evil.ssp" in err
    assert victim.read_text().endswith("original\n")
