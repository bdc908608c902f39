"""``verify report RESULTS.json [-o DIR]``: render index.html, report.md and junit.xml again
from a results.json that ``verify``, ``verify falsify`` or ``verify requirements/`` wrote,
and the figure files it names (``figures/`` beside it), without running anything.

The reports are the bytes the verification wrote (it renders them from the same file), so
a results.json kept as a CI artefact gives back its reports. ``-o`` writes them to another
folder (default: the folder of RESULTS.json). Exit code 0 when written; 2 for a results
file that is missing, not JSON, not of this tool, edited so that its verdicts contradict its
requirements, or naming a figure that is missing or altered (one line: file, line, field).
The verdict itself is in the reports and in ``verify``'s exit code, not in this one.
"""

from __future__ import annotations

import sys
from pathlib import Path


def add_arguments(parser) -> None:
    """RESULTS.json and ``-o DIR``."""
    parser.add_argument("results", metavar="RESULTS.json",
                        help="a results.json written by verify or verify falsify")
    parser.add_argument("-o", "--out", metavar="DIR", help="folder for the reports "
                        "(default: the folder of RESULTS.json)")


def run(args) -> int:
    """Render the reports of ``args.results``; 0 when written."""
    from ..report.render import render
    from ..report.results import SCHEMA
    from ..report.results_file import read_results
    res, figures = read_results(args.results)
    written = render(res, figures, Path(args.out) if args.out else Path(args.results).parent)
    print(f"reports in {written[0].parent}/: {', '.join(p.name for p in written)}")
    if res["schema"] == SCHEMA and "figures" not in res:
        print("note: this results.json names no figure files (an earlier version wrote it): "
              "index.html is without the signal plots", file=sys.stderr)
    return 0
