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


def test_campaign_row(tmp_path):
    d = tmp_path / "reports" / "c"
    d.mkdir(parents=True)
    res = {"file": "requirements/c.yaml", "source": "paper §IX", "passed": False,
           "requirements": [], "sweep": None, "search": None,
           "campaign": {"samples": 4, "requested": 4, "passed": 3, "required": 0.9,
                        "verdict": "fail", "sampler": "sobol", "source": "paper §IX",
                        "vary": [{"parameter": "push.force"}],
                        "pass_probability": {"estimate": 0.75, "low": 0.194, "high": 0.994,
                                             "confidence": 0.95},
                        "requirements": [{"id": "w", "margin_percentiles": {"min": 1.0},
                                          "sensitivity": [{"parameter": "push.force",
                                                           "rank_correlation": -0.8}]}]}}
    (d / "results.json").write_text(json.dumps(res))
    text = table_mod.table(table_mod._load(tmp_path / "reports"))
    assert ("| `c.yaml` | campaign: P(pass) ≥ 0.9 at 0.95 confidence (sobol, 1 varied values) | "
            "paper §IX | **FAIL** | 3/4 pass, P = 0.750 [0.194, 0.994]; most sensitive: "
            "push.force (-0.80) | — |") in text
