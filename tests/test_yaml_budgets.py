"""The bounded YAML loader: alias expansion and nesting budgets enforced while composing,
custom tags, the merge key, NUL, non-UTF-8 and unreadable files refused with file:line, and
messages that never print a whole expanded value. Each case is also an exit-2 one-liner of
the CLI (vehicle, scenario and requirement files all go through the same loader)."""

from __future__ import annotations

from pathlib import Path

import pytest

from verifier.cli import main
from verifier.errors import InputError
from verifier.yamlfile import MAX_DEPTH, MAX_VALUES, load_yaml, load_yaml_text


def _err(text: str) -> InputError:
    with pytest.raises(InputError) as info:
        load_yaml_text(text, "f.yaml")
    return info.value


def test_values_within_the_budgets_load_with_aliases_shared():
    node = load_yaml_text("a: &x [1, 2]\nb: *x\nc: " + "[" * (MAX_DEPTH - 1) + "]" *
                          (MAX_DEPTH - 1) + "\n", "f.yaml")
    assert node.value["a"] == node.value["b"] == [1, 2]
    assert node.line("b") == 2


def test_alias_bomb_refused_at_the_line_of_the_alias():
    # 2**40 leaves once expanded; refused after composing fewer than MAX_VALUES values
    text = "a0: &x0 [lol]\n" + "".join(f"a{i}: &x{i} [*x{i - 1}, *x{i - 1}]\n"
                                        for i in range(1, 40)) + "title: *x39\n"
    err = _err(text)
    assert f"more than {MAX_VALUES} values" in err.message
    # the budget is crossed by the alias whose cumulative expansion passes MAX_VALUES:
    # 2 * (2 + 4 + ... + 2**k) > MAX_VALUES first at k = 16, the line of a16
    assert err.line == 17 and "'*x15'" in err.message


def test_exact_expansion_count_at_the_budget_edge():
    # root mapping, key a, the anchored list and its m scalars, key b, list b, n aliases of
    # m + 1 values each: 4 + (m + 1) * (n + 1) values in all
    m = 99
    n = (MAX_VALUES - 4) // (m + 1) - 1
    anchor = f"a: &s [{', '.join(['0'] * m)}]\n"
    ok = anchor + f"b: [{', '.join(['*s'] * n)}]\n"
    assert 4 + (m + 1) * (n + 1) <= MAX_VALUES
    assert len(load_yaml_text(ok, "f.yaml").value["b"]) == n
    err = _err(anchor + f"b: [{', '.join(['*s'] * (n + 1))}]\n")
    assert 4 + (m + 1) * (n + 2) > MAX_VALUES
    assert f"more than {MAX_VALUES} values" in err.message and err.line == 2


def test_nesting_and_recursion():
    assert "nesting deeper" in _err("a: " + "[" * 3000 + "]" * 3000).message
    assert "nesting deeper" in _err("a: " + "{b: " * 200 + "1" + "}" * 200).message
    err = _err("a: &r\n  - 1\n  - *r\n")
    assert "refers to a node that contains it" in err.message and err.line == 3


@pytest.mark.parametrize("text, fragment, line", [
    ("a: 1\nb: !foo x\n", "YAML tag '!foo'", 2),
    ("a: !!python/name:os.system ''\n", "'!!python/name:os.system'", 1),
    ("a: !!python/object/apply:os.system [ls]\n", "'!!python/object/apply:os.system'", 1),
    ("a: !!binary aGk=\n", "'!!binary'", 1),
    ("b: &b {x: 1}\nc:\n  <<: *b\n", "merge key '<<'", 3),
    ("a: 1\nb: x\0y\n", "NUL character", 2),
    ("a: 1\n? [k]\n: v\n", "a mapping key must be plain text", 2),
    ("a: !!int x1\n", "invalid !!int value", 1),
    ("a: [1\n", "YAML syntax error", 2),
    ("a: 1\nb: \x07\n", "is not allowed in YAML", 2),
])
def test_refused_with_file_and_line(text, fragment, line):
    err = _err(text)
    assert fragment in err.message and err.file == "f.yaml" and err.line == line


def test_dates_stay_text():
    assert load_yaml_text("d: 2024-01-02\n", "f.yaml").value == {"d": "2024-01-02"}


def test_files_non_utf8_device_folder_missing(tmp_path):
    bad = tmp_path / "v.yaml"
    bad.write_bytes(b"a: 1\nb: caf\xe9\n")
    with pytest.raises(InputError) as info:
        load_yaml(bad)
    assert info.value.line == 2 and "not UTF-8" in info.value.message
    for path, fragment in ((tmp_path, "is a folder"), (tmp_path / "none.yaml", "cannot read"),
                           (Path("/dev/zero"), "larger than")):
        with pytest.raises(InputError, match=fragment):
            load_yaml(path)


def _cli(argv, capsys):
    rc = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return rc, err.strip()


def test_cli_vehicle_and_scenario_non_utf8(tmp_path, capsys):
    veh = tmp_path / "veh.yaml"
    veh.write_bytes(b"# vehicle\nmass: 1 kg \xff\n")
    rc, err = _cli(["design", "--vehicle", str(veh)], capsys)
    assert rc == 2 and err.startswith(f"error: {veh}:2: not UTF-8")
    scen = tmp_path / "scen.yaml"
    scen.write_bytes(b"scenario:\n  duration: 1 s\n  seed: 1 # \xc3\n")
    rc, err = _cli(["simulate", str(scen), "--log", str(tmp_path / "r.mcap")], capsys)
    assert rc == 2 and err.startswith(f"error: {scen}:3: not UTF-8")
    assert not (tmp_path / "r.mcap").exists()


def test_cli_requirement_file_is_a_device(tmp_path, capsys):
    rc, err = _cli(["/dev/zero", "--out", str(tmp_path / "o")], capsys)
    assert rc == 2 and "error: /dev/zero" in err


def test_message_never_prints_an_expanded_value():
    from verifier.requirements.loader import requirement_file_from_text

    chain = ", ".join(["&y0 [abcdefgh, abcdefgh]"] + [f"&y{i} [*y{i - 1}, *y{i - 1}]"
                                                     for i in range(1, 15)])
    text = ("id: r\ntitle: [" + chain + "]\nscenario:\n  duration: 1 s\nrequirements:\n"
            "  - id: up\n    text: t\n    no_event: {signal: plant.fallen}\n")
    with pytest.raises(InputError) as info:
        requirement_file_from_text(text, "r.yaml")
    assert info.value.line == 2 and len(str(info.value)) < 300


def test_the_quick_reader_pattern_is_pyyamls_set_of_characters():
    """PyYAML's reader pattern (read from its source, the independent truth) and the quick
    equivalent put in its place match exactly the same code points, surrogates included."""
    import ast
    import re
    import subprocess
    import sys

    import yaml.reader

    from verifier import yamlfile

    tree = ast.parse(Path(yaml.reader.__file__).read_text(encoding="utf-8"))
    theirs = [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
              and isinstance(n.value, str) and n.value.startswith("[^")]
    assert theirs == [yamlfile.YAML_NON_PRINTABLE]
    every = "".join(map(chr, range(0x110000)))
    refused = re.compile(theirs[0]).findall(every)
    # YAML 1.1's non-printable set: the surrogates, C0 less TAB LF CR, DEL and C1 less NEL,
    # U+FFFE and U+FFFF
    assert len(refused) == 2048 + (32 - 3) + (33 - 1) + 2
    assert re.compile(yamlfile.NON_PRINTABLE_RANGES).findall(every) == refused
    # in a new process the reader gets the quick pattern, and still refuses a control char
    code = ("import yaml.reader, verifier.yamlfile as y\n"
            "print(yaml.reader.Reader.NON_PRINTABLE.pattern == y.NON_PRINTABLE_RANGES)\n"
            "try:\n    y.load_yaml_text('a: \\x07', 'f.yaml')\nexcept Exception as e:\n"
            "    print(e)\n")
    out = subprocess.run([sys.executable, "-c", "import verifier.yamlfile\n" + code],
                         capture_output=True, text=True, timeout=60).stdout.splitlines()
    assert out == ["True", "f.yaml:1: character U+0007 is not allowed in YAML"]
