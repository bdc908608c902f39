"""Every malformed requirement file of tests/requirements_bad/ exits 2 with one line
``file:line: message``, never a traceback.

Each file states what it expects: its first line ``# expect: <fragment of the message>``
and the marker ``# <- error`` on the line the message must point at.
"""

import re
from pathlib import Path

import pytest

from verifier.cli import main

CORPUS = sorted((Path(__file__).parent / "requirements_bad").glob("*.yaml"))


def test_corpus_is_large_enough():
    assert len(CORPUS) >= 20


def _expectation(path: Path):
    lines = path.read_text(encoding="utf-8").splitlines()
    fragment = re.match(r"# expect: (.*?)(  # <- error)?$", lines[0]).group(1)
    marked = [i + 1 for i, line in enumerate(lines) if "# <- error" in line]
    assert len(marked) == 1, f"{path.name}: one '# <- error' marker"
    return fragment, marked[0]


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_malformed_file_gives_one_line_and_exit_2(path, capsys, tmp_path):
    fragment, line = _expectation(path)
    rc = main([str(path), "--out", str(tmp_path / "out")])
    out, err = capsys.readouterr()
    assert rc == 2
    assert "Traceback" not in err and "Traceback" not in out
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    prefix = f"error: {path}:{line}: "
    assert lines[0].startswith(prefix), f"{lines[0]!r} does not start with {prefix!r}"
    assert fragment in lines[0]
    assert not (tmp_path / "out").exists()     # nothing written for an invalid file
