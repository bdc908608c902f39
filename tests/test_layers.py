"""The layer contract (.importlinter) holds, checked by import-linter itself; and the
contract is not vacuous: a wrong-way import planted in a copy of the package breaks it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _lint(package_root: Path) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("lint-imports")
    env = dict(os.environ, PYTHONPATH=str(package_root))
    return subprocess.run([str(exe), "--no-cache", str(ROOT / ".importlinter")],
                          cwd=package_root, env=env, capture_output=True, text=True,
                          timeout=300)


def test_layer_contract_is_kept():
    result = _lint(ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "2 kept, 0 broken" in result.stdout


def test_a_wrong_way_import_breaks_the_contract(tmp_path):
    shutil.copytree(ROOT / "verifier", tmp_path / "verifier",
                    ignore=shutil.ignore_patterns("__pycache__"))
    units = tmp_path / "verifier" / "units.py"
    # the lowest layer importing the report, inside a function as hidden edges were
    units.write_text(units.read_text() + "\n\ndef _planted():\n"
                     "    from .report import html  # noqa: F401\n")
    master = tmp_path / "verifier" / "master" / "fmu.py"
    master.write_text(master.read_text() + "\nfrom ..design import lqr  # noqa: E402,F401\n")
    result = _lint(tmp_path)
    assert result.returncode != 0
    assert "verifier.units is not allowed to import verifier.report" in result.stdout
    assert "verifier.master is not allowed to import verifier.design" in result.stdout
