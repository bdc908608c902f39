"""The README's user guide says what the code does: the controller interface table matches
the closed loop's connections and the project's Controller.fmu, and the "own controller"
recipe, run as written, gives a system that verifies like the default one."""

import re
import shutil
from pathlib import Path

import pytest
from fmpy import read_model_description

from verifier.log import read_log
from verifier.master.fmu import sha256 as _sha256
from verifier.master.run import default_ssp
from verifier.system.closed_loop import CONNECTIONS

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _section(title: str) -> str:
    start = README.index(f"## {title}\n")
    end = README.index("\n## ", start + 1)
    return README[start:end]


def _controller_table() -> dict[str, dict]:
    rows = {}
    for line in _section("Using your own controller FMU").splitlines():
        m = re.match(r"\| `(\w+)` \| (input|output) \| (Real|Integer) \| (.*?) \| (.*) \|$", line)
        if m:
            name, causality, typ, unit, peer = m.groups()
            rows[name] = {"causality": causality, "type": typ, "unit": unit, "peer": peer}
    return rows


@pytest.fixture(scope="module")
def build_dir():
    return Path(default_ssp()).parent


def test_controller_table_is_the_closed_loops_interface(build_dir):
    rows = _controller_table()
    wired = {}
    for se, sc, ee, ec in CONNECTIONS:
        if ee == "controller":
            wired[ec] = ("input", f"{se}.{sc}")
        if se == "controller":
            wired[sc] = ("output", f"{ee}.{ec}")
    assert set(rows) == set(wired)
    md = {v.name: v for v in
          read_model_description(str(build_dir / "Controller.fmu")).modelVariables}
    for name, row in rows.items():
        causality, peer = wired[name]
        assert row["causality"] == causality, name
        assert f"`{peer}`" in row["peer"], name
        assert md[name].causality == causality and md[name].type == row["type"], name
        if row["type"] == "Real":
            assert row["unit"] == f"`{md[name].unit}`", name


def test_own_controller_recipe_runs_as_written(build_dir, tmp_path, monkeypatch):
    from verifier.requirements import verify_file
    from verifier.requirements.loader import load_requirement_file

    section = _section("Using your own controller FMU")
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    system_line = re.search(r"```yaml\n(system: \S+)", section).group(1)
    (tmp_path / "fmus").mkdir()
    (tmp_path / "fmus" / "build").symlink_to(build_dir, target_is_directory=True)
    (tmp_path / "my").mkdir()
    # "your own" controller: the project's binary under another name and path
    shutil.copy(build_dir / "Controller.fmu", tmp_path / "my" / "MyController.fmu")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "my_loop.ssp").is_file()

    body = ("id: own\ntitle: own controller\nscenario:\n  duration: 2 s\n  seed: 1\n"
            "  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}\n"
            "requirements:\n  - id: tracking\n    text: t\n"
            "    tracks: {signal: plant.x_t, reference: scenario.x_ref, tolerance: 10 cm,"
            " lag: 1 s}\n")
    (tmp_path / "own.yaml").write_text(system_line + "\n" + body)
    (tmp_path / "default.yaml").write_text(body)
    own, _ = verify_file(load_requirement_file(tmp_path / "own.yaml"), tmp_path / "r1")
    ref, _ = verify_file(load_requirement_file(tmp_path / "default.yaml"), tmp_path / "r2")
    meta = read_log(own.nominal.log).metadata
    assert meta["run"]["ssp"] == "my_loop.ssp"
    assert meta["sha256"]["controller"] == _sha256(tmp_path / "my" / "MyController.fmu")
    # the same binary in the user's system verifies exactly as the default system
    [a], [b] = own.nominal.results, ref.nominal.results
    assert a.passed and a.margin == b.margin and a.worst_time == b.worst_time
