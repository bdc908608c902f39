"""scripts/requirements_table.py writes the table from results.json between the markers."""

import importlib.util
import json
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "requirements_table.py"
spec = importlib.util.spec_from_file_location("requirements_table", SCRIPT)
table_mod = importlib.util.module_from_spec(spec)
spec.loader.exec_module(table_mod)


def _results(tmp_path, margin):
    d = tmp_path / "reports" / "x"
    d.mkdir(parents=True)
    res = {"file": "requirements/x.yaml", "source": "paper §II", "passed": margin > 0,
           "requirements": [{"id": "tracking", "text": "±10 cm", "source": "paper §II",
                             "passed": margin > 0, "margin": margin, "unit": "cm",
                             "worst_time": 12.5}],
           "sweep": None,
           "search": {"parameter": "push.force", "minimum": 4.0, "unit": "N", "found": 5.25,
                      "first_fail": 5.3, "passed": True, "source": "paper §VII"}}
    (d / "results.json").write_text(json.dumps(res))
    return tmp_path / "reports"


def test_table_between_markers_and_rest_untouched(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\nintro\n\n{table_mod.START}\nold\n{table_mod.END}\n\nafter\n")
    assert table_mod.main(["--results", str(_results(tmp_path, 3.21)),
                           "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert text.startswith("# title\n\nintro\n\n") and text.endswith("\n\nafter\n")
    assert "old" not in text
    assert "| `x.yaml` | `tracking`: ±10 cm | paper §II | pass | +3.21 cm | 12.50 s |" in text
    assert "5.25 N" in text
    again = text
    table_mod.main(["--results", str(tmp_path / "reports"), "--readme", str(readme)])
    assert readme.read_text() == again          # idempotent


def test_missing_markers_append_a_section(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# title\n")
    table_mod.main(["--results", str(_results(tmp_path, -1.0)), "--readme", str(readme)])
    text = readme.read_text()
    assert text.startswith("# title\n") and table_mod.START in text and "**FAIL**" in text


def test_no_results_is_an_error(tmp_path):
    assert table_mod.main(["--results", str(tmp_path), "--readme", str(tmp_path / "R.md")]) == 2
