"""The Markdown summary, the JUnit XML and the CI step summary of a comparison."""

import xml.etree.ElementTree as ET

from benchharness.compare import (
    compare,
    to_markdown,
)
from benchharness.compare.render import append_step_summary, to_junit


def _mixed_result(gate, make_row):
    rows = gate.rows()
    base = [*rows, make_row(cell_id="c9", alpha=9.0)]
    base[0] = {**base[0], "err_own": 1e-13}
    return compare(gate.side(base), gate.side([*rows, make_row(cell_id="c8", alpha=8.0)]))


def test_junit_has_one_case_per_cell_and_failures_carry_reasons(gate, make_row):
    result = _mixed_result(gate, make_row)
    root = ET.fromstring(ET.tostring(to_junit(result).getroot()))
    suite = root.find("testsuite")
    cases = suite.findall("testcase")
    assert len(cases) == int(suite.get("tests")) == len(gate.CELLS) + 2
    assert int(suite.get("failures")) == 2 and int(suite.get("skipped")) == 1
    failed = {c.get("name").split("[")[-1].rstrip("]"): c.find("failure").get("message")
              for c in cases if c.find("failure") is not None}
    assert set(failed) == {"c0", "c9"}
    assert failed["c9"].startswith("missing from the run")
    assert "err_own 1.00e-09 > 1.00e-10" in failed["c0"]


def test_markdown_lists_failing_cells_first(gate, make_row):
    md = to_markdown(_mixed_result(gate, make_row))
    assert md.startswith("## benchharness compare, case `hand`: FAILED: 2 of 7 cells regressed")
    regressions = md[md.index("### Regressions"):md.index("### Improvements")]
    assert "`c0`" in regressions and "`c9`" in regressions and "`c1`" not in regressions
    assert "### New cells (1" in md and "`c8`" in md
    assert "| 6 | 6 | 5 | 0 | 2 | 0 | 1 | 1 |" in md


def test_step_summary_is_appended(tmp_path):
    target = tmp_path / "summary.md"
    target.write_text("earlier step\n")
    assert append_step_summary("## ours\n", env={"GITHUB_STEP_SUMMARY": str(target)}) == target
    assert target.read_text() == "earlier step\n## ours\n\n"
    assert append_step_summary("x", env={}) is None
