"""``verify DIR`` runs every file and writes a combined summary; exit codes 0 / 1 / 2."""

import json

from junitparser import JUnitXml

from verifier.cli import main
from test_requirements_sweep_search import REQ, stand_in  # noqa: F401  (fixture)


def test_folder_run_with_combined_summary(tmp_path, stand_in, capsys):  # noqa: F811
    folder = tmp_path / "reqs"
    folder.mkdir()
    (folder / "a_pass.yaml").write_text(REQ.replace("id: tilt", "id: a_pass"))
    (folder / "b_fail.yaml").write_text(REQ.replace("id: tilt", "id: b_fail")
                                        .replace("to: 30 deg, step: 10 deg", "to: 40 deg, step: 40 deg"))
    out = tmp_path / "reports"
    rc = main([str(folder), "--out", str(out), "--jobs", "1"])
    stdout = capsys.readouterr().out
    assert rc == 1
    # plain progress lines when not on a terminal
    assert "[1/" in stdout and "summary: 1/2 files pass" in stdout
    for stem in ("a_pass", "b_fail"):
        for name in ("index.html", "report.md", "junit.xml", "results.json"):
            assert (out / stem / name).is_file()
    summary = json.loads((out / "results.json").read_text())
    assert [f["passed"] for f in summary["files"]] == [True, False]
    xml = JUnitXml.fromfile(str(out / "junit.xml"))
    assert {s.name for s in xml} == {"a_pass", "b_fail"}
    assert "Verification summary: 1/2 files pass" in (out / "report.md").read_text()


def test_all_pass_exit_0(tmp_path, stand_in):  # noqa: F811
    path = tmp_path / "tilt.yaml"
    path.write_text(REQ)
    assert main([str(path), "--out", str(tmp_path / "o"), "--jobs", "1"]) == 0


def test_bad_jobs_and_missing_path(tmp_path, capsys):
    assert main([str(tmp_path / "nope.yaml")]) == 2
    assert "no such file" in capsys.readouterr().err
    path = tmp_path / "tilt.yaml"
    path.write_text(REQ)
    assert main([str(path), "--jobs", "0"]) == 2
