"""The regression gate's judgements, baseline files and renderers (``benchharness.compare``)."""

import math
import xml.etree.ElementTree as ET

import pandas as pd
import pytest

from benchharness.compare import (
    BASELINE_COLUMNS,
    Table,
    Thresholds,
    case_compare_table,
    compare,
    read_baseline,
    read_run,
    thresholds_from_case,
    write_baseline,
)
from benchharness.compare_output import append_step_summary, to_junit, to_markdown
from benchharness.errors import InvalidBaseline, InvalidCase, InvalidParameter, InvalidRun
from benchharness.schema import iters_own_col
from benchharness.store import RunFolder

NAN = math.nan
I4, I8 = iters_own_col(1e-4), iters_own_col(1e-8)

#: cell id -> overrides of conftest's default row (a converged, certified GeLMA cell)
CELLS = {
    "c0": {"alpha": 2.0},
    "c1": {"alpha": 5.0},
    "c2": {"algorithm": "fista", "alpha": 0.1, "own_truth": "x_lasso", "status": "max_iter"},
    "c3": {"algorithm": "ista", "alpha": 0.1, "own_truth": "x_lasso",
           "truth_status": "solved_unverified"},
    "c4": {"seed": 1, I8: NAN},
}


def _rows(make_row, case="hand", run="run-a", cells=CELLS):
    return [make_row(cell_id=cid, case=case, run=run, **o) for cid, o in cells.items()]


def _write_run(path, rows, *, status="complete", case="hand", **manifest):
    folder = RunFolder(path)
    folder.write_manifest({"status": "running", "case": case, **manifest})
    for row in rows:
        folder.write_cell(row)
    if status == "complete":
        folder.finalize()
    folder.write_manifest({"status": status, "case": case, **manifest})
    return folder.path


def _table(rows, case="hand"):
    """An in-memory side of a comparison, straight from hand-made rows."""
    frame = pd.DataFrame(rows)[list(BASELINE_COLUMNS)]
    return Table("mem", case, frame, True, {})


@pytest.fixture
def run_dir(tmp_path, make_row):
    return _write_run(tmp_path / "run-a", _rows(make_row))


def _flagged(result):
    return {c.cell.cell_id: [(f.check, f.column) for f in c.regressions] for c in result.failed}


def test_run_compared_with_itself_finds_nothing(run_dir):
    result = compare(read_baseline(run_dir), read_run(run_dir))
    assert result.exit_code == 0
    assert len(result.matched) == len(CELLS)
    assert [c.findings for c in result.cells] == [()] * len(CELLS)
    assert not result.missing and not result.new and not result.rematched


def test_csv_baseline_round_trips_exactly(run_dir, tmp_path):
    out = write_baseline(read_run(run_dir), tmp_path / "baselines" / "hand.csv")
    assert out.read_text().splitlines()[0] == ",".join(BASELINE_COLUMNS)
    baseline, run = read_baseline(out), read_run(run_dir)
    pd.testing.assert_frame_equal(baseline.frame, run.frame)
    assert baseline.case == "hand"
    assert compare(baseline, run).exit_code == 0


def test_baseline_file_is_compact_text(make_row, tmp_path):
    rows = _rows(make_row)
    rows[0].update(seconds_algorithm=0.0123456789, err_own=0.1 + 0.2)
    out = write_baseline(_table(rows), tmp_path / "hand.csv")
    raw = pd.read_csv(out, dtype=str, keep_default_na=False, comment="#").set_index("cell_id")
    assert raw.loc["c0", I8] == "250"  # whole iterations
    assert raw.loc["c4", I8] == ""  # never reached
    assert raw.loc["c0", "seconds_algorithm"] == "0.0123"  # three figures of a noisy timing
    assert float(raw.loc["c0", "err_own"]) == 0.1 + 0.2  # errors exactly
    assert list(raw.index) == ["c2", "c0", "c1", "c3", "c4"]  # by key: seed, then algorithm


# One edit per case: the baseline is made better than the run in one respect; exactly
# that cell must be flagged, for exactly that reason.
BETTER_BASELINES = {
    "lower-error": ("c1", {"err_own": 1e-12}, [("err_own", "err_own")], "err_own 1.00e-09 >"),
    "fewer-iterations": ("c0", {I4: 100.0}, [("iters", I4)], f"{I4} 150 > 112.0"),
    "eps-reached": ("c4", {I8: 240.0}, [("reach", I8)], "eps=1e-08 no longer reached"),
    "converged": ("c2", {"status": "converged"}, [("status", "status")],
                  "status converged -> max_iter"),
    "certified": ("c3", {"truth_status": "certified"}, [("truth_status", "truth_status")],
                  "truth_status certified -> solved_unverified"),
}


@pytest.mark.parametrize(("cell", "edit", "expected", "text"), BETTER_BASELINES.values(),
                         ids=BETTER_BASELINES.keys())
def test_better_baseline_flags_exactly_the_edited_cell(make_row, tmp_path, cell, edit, expected,
                                                       text):
    run = _table(_rows(make_row))
    better = [{**row, **edit} if row["cell_id"] == cell else row for row in _rows(make_row)]
    csv = write_baseline(_table(better), tmp_path / "hand.csv")
    result = compare(read_baseline(csv), run)
    assert result.exit_code == 1
    assert _flagged(result) == {cell: expected}
    assert text in to_markdown(result)
    assert not result.improved


def test_cell_missing_from_the_run_is_a_regression_and_new_ones_are_not(make_row, tmp_path):
    rows = _rows(make_row)
    gone = make_row(cell_id="c9", alpha=9.0)
    extra = make_row(cell_id="c8", alpha=8.0)
    result = compare(_table([*rows, gone]), _table([*rows, extra]))
    assert result.exit_code == 1
    assert _flagged(result) == {"c9": [("missing", "cell_id")]}
    assert [c.cell.cell_id for c in result.missing] == ["c9"]
    assert [c.cell.cell_id for c in result.new] == ["c8"]
    assert compare(_table(rows), _table([*rows, extra])).exit_code == 0  # new never fails


def test_worse_baseline_lists_improvements_and_passes(make_row):
    run = _rows(make_row)
    base = _rows(make_row, cells={
        **CELLS,
        "c0": {**CELLS["c0"], "err_own": 1e-6, I4: 300.0, "truth_status": "solved_unverified"},
        "c2": {**CELLS["c2"], "status": "converged"},  # a regression, to see both at once
        "c4": {**CELLS["c4"], "status": "max_iter"},
    })
    run[4]["status"] = "converged"  # c4 converges now
    result = compare(_table(base), _table(run))
    assert result.exit_code == 1
    assert _flagged(result) == {"c2": [("status", "status")]}
    improved = {c.cell.cell_id: [(f.check, f.column) for f in c.improvements]
                for c in result.improved}
    assert improved == {"c0": [("err_own", "err_own"), ("iters", I4),
                               ("truth_status", "truth_status")],
                        "c4": [("status", "status")]}
    md = to_markdown(result)
    assert md.index("### Regressions") < md.index("### Improvements") < md.index("### Counts")
    assert "err_own 1.00e-06 -> 1.00e-09 (lower)" in md


# (baseline, run, flagged?) at the default thresholds: x10 above a 1e-10 floor for
# err_own, +10% + 2 iterations for iters_own_<eps>.
ERR_BOUNDS = [
    (1e-9, 1e-9 * (1 + 1e-14), False),  # round-off
    (1e-9 * (1 + 1e-14), 1e-9, False),
    (1e-9, 1e-8, False),  # exactly x10 is allowed
    (1e-9, 1.001e-8, True),
    (1e-13, 9.9e-11, False),  # x990 but below the floor: round-off near 1e-12
    (1e-13, 1.01e-10, True),
    (1e-9, math.inf, True),  # diverged
    (1e-9, NAN, True),  # no error to the own truth any more
    (NAN, 1e-3, False),  # nothing to compare with
]


@pytest.mark.parametrize(("base", "run", "flagged"), ERR_BOUNDS)
def test_err_own_bounds(make_row, base, run, flagged):
    result = compare(_table([make_row(err_own=base)]), _table([make_row(err_own=run)]))
    assert bool(result.failed) is flagged


ITER_BOUNDS = [
    (100.0, 112.0, False),
    (100.0, 113.0, True),
    (3.0, 5.0, False),  # the slack: one crossing moved by two iterations is noise
    (3.0, 6.0, True),
    (100.0, NAN, True),  # no longer reached
    (NAN, 100.0, False),  # newly reached: an improvement
]


@pytest.mark.parametrize(("base", "run", "flagged"), ITER_BOUNDS)
def test_iteration_bounds(make_row, base, run, flagged):
    result = compare(_table([make_row(**{I4: base})]), _table([make_row(**{I4: run})]))
    assert bool(result.failed) is flagged


def test_round_off_differences_everywhere_never_flag(make_row):
    base = _rows(make_row)
    run = [{**r, "err_own": r["err_own"] * (1 + 1e-14), "seconds_algorithm": 0.5} for r in base]
    for r in run:
        for col in (I4, I8):
            r[col] = r[col] * (1 + 1e-14)
    result = compare(_table(base), _table(run))
    assert result.exit_code == 0
    assert not result.improved


def test_timings_are_reported_and_gate_only_when_asked(make_row):
    base = [make_row(cell_id="c0", seconds_algorithm=0.1),
            make_row(cell_id="c1", alpha=5.0, seconds_algorithm=0.001)]
    run = [make_row(cell_id="c0", seconds_algorithm=1.0),
           make_row(cell_id="c1", alpha=5.0, seconds_algorithm=0.1)]
    ungated = compare(_table(base), _table(run))
    assert ungated.exit_code == 0
    md = to_markdown(ungated)
    assert "baseline 0.101 s, run 1.1 s" in md and "do not gate" in md
    gated = compare(_table(base), _table(run), Thresholds(gate_time=3.0))
    # c1 grew x100 but stays under 3 x the 0.05 s floor
    assert _flagged(gated) == {"c0": [("time", "seconds_algorithm")]}


def test_cells_whose_id_changed_match_by_key(make_row):
    rows = _rows(make_row)
    renamed = [{**r, "cell_id": "old-" + r["cell_id"]} for r in rows]
    result = compare(_table(renamed), _table(rows))
    assert result.exit_code == 0
    assert len(result.rematched) == len(rows)
    assert {c.baseline_id for c in result.rematched} == {"old-" + c for c in CELLS}
    assert "Matched by key" in to_markdown(result)


def test_ambiguous_key_matches_nothing(make_row):
    base = [make_row(cell_id="a1"), make_row(cell_id="a2")]  # same key, e.g. other max_iter
    run = [make_row(cell_id="b1")]
    result = compare(_table(base), _table(run))
    assert sorted(c.cell.cell_id for c in result.missing) == ["a1", "a2"]
    assert [c.cell.cell_id for c in result.new] == ["b1"]


def test_different_case_is_refused(make_row):
    with pytest.raises(InvalidBaseline, match="of case 'other' but run mem is of case 'hand'"):
        compare(_table(_rows(make_row, case="other"), case="other"), _table(_rows(make_row)))


# -- thresholds ----------------------------------------------------------------------------
def test_case_table_sets_thresholds_and_overrides_win():
    t = thresholds_from_case({"err_factor": 1000, "iter_slack": 0, "gate_time": 2})
    assert (t.err_factor, t.iter_slack, t.gate_time, t.iter_share) == (1000.0, 0, 2.0, 0.1)
    t2 = t.with_overrides({"err_factor": 10.0, "iter_share": None})
    assert (t2.err_factor, t2.iter_slack, t2.iter_share) == (10.0, 0, 0.1)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"err_fator": 3}, "unknown compare threshold 'err_fator'; known: err_factor"),
        ({"err_factor": 0.5}, "err_factor must be a number >= 1, got 0.5"),
        ({"err_factor": "10"}, "err_factor must be a number >= 1, got '10'"),
        ({"iter_slack": 1.5}, "iter_slack must be a whole number >= 0"),
        ({"gate_time": True}, "gate_time must be a ratio >= 1, got True"),
        ({"err_floor": math.nan}, "err_floor must be a number >= 0"),
        ({"iter_share": -0.1}, "iter_share must be a number >= 0"),
    ],
)
def test_bad_compare_table_says_what_is_wrong(table, message):
    with pytest.raises(InvalidCase) as info:
        thresholds_from_case(table, source="case smoke")
    assert str(info.value).startswith("case smoke: [compare]: ")
    assert message in str(info.value)


def test_thresholds_check_their_values():
    with pytest.raises(InvalidParameter, match="time_floor"):
        Thresholds(time_floor=-1.0)


def test_run_manifest_gives_the_compare_table(tmp_path, make_row):
    # the runner stores the table raw under "compare" and the case text under "case_text"
    text = "[compare]\nerr_factor = 1000\niter_share = 0.5\n"
    table = {"err_factor": 1000, "iter_share": 0.5}
    stored = _write_run(tmp_path / "r", _rows(make_row), case_text=text, compare=table)
    assert read_run(stored).compare_table == table
    assert case_compare_table({"case_text": text}, source="m") == table  # text only: parsed
    assert case_compare_table({"case": "hand"}, source="m") == {}
    with pytest.raises(InvalidCase, match="^m: the case text in its manifest"):
        case_compare_table({"case_text": "[compare\n"}, source="m")


# -- reading and writing -------------------------------------------------------------------
def test_bad_baseline_files(tmp_path, make_row):
    with pytest.raises(InvalidBaseline, match="no such file or run folder"):
        read_baseline(tmp_path / "nope.csv")
    good = write_baseline(_table(_rows(make_row)), tmp_path / "good.csv")
    df = pd.read_csv(good, comment="#")
    df.drop(columns=["err_own", "status"]).to_csv(tmp_path / "cols.csv", index=False)
    with pytest.raises(InvalidBaseline, match="missing columns status, err_own"):
        read_baseline(tmp_path / "cols.csv")
    df.assign(err_own="small").to_csv(tmp_path / "text.csv", index=False)
    with pytest.raises(InvalidBaseline, match="column err_own holds values that are not numbers"):
        read_baseline(tmp_path / "text.csv")
    df.assign(cell_id="same").to_csv(tmp_path / "dup.csv", index=False)
    with pytest.raises(InvalidBaseline, match="cell_id same appears more than once"):
        read_baseline(tmp_path / "dup.csv")
    df.iloc[:0].to_csv(tmp_path / "empty.csv", index=False)
    with pytest.raises(InvalidBaseline, match="has no cells"):
        read_baseline(tmp_path / "empty.csv")
    (tmp_path / "blank.csv").write_text("")
    with pytest.raises(InvalidBaseline, match="unreadable as CSV"):
        read_baseline(tmp_path / "blank.csv")
    pd.concat([df, df.assign(case="other", cell_id=df["cell_id"] + "x")]).to_csv(
        tmp_path / "mixed.csv", index=False)
    with pytest.raises(InvalidBaseline, match="several cases: hand, other"):
        read_baseline(tmp_path / "mixed.csv")


def test_full_results_csv_is_a_baseline_too(run_dir):
    baseline = read_baseline(run_dir / "results.csv")
    assert compare(baseline, read_run(run_dir)).exit_code == 0


def test_baseline_needs_a_finished_run(tmp_path, make_row):
    partial = _write_run(tmp_path / "partial", _rows(make_row), status="running")
    table = read_run(partial)
    assert table.cells == len(CELLS) and not table.complete
    with pytest.raises(InvalidRun, match="is not complete"):
        write_baseline(table, tmp_path / "b.csv")


# -- renderers -----------------------------------------------------------------------------
def _mixed_result(make_row):
    rows = _rows(make_row)
    base = [*rows, make_row(cell_id="c9", alpha=9.0)]
    base[0] = {**base[0], "err_own": 1e-13}
    return compare(_table(base), _table([*rows, make_row(cell_id="c8", alpha=8.0)]))


def test_junit_has_one_case_per_cell_and_failures_carry_reasons(make_row):
    result = _mixed_result(make_row)
    root = ET.fromstring(ET.tostring(to_junit(result).getroot()))
    suite = root.find("testsuite")
    cases = suite.findall("testcase")
    assert len(cases) == int(suite.get("tests")) == len(CELLS) + 2
    assert int(suite.get("failures")) == 2 and int(suite.get("skipped")) == 1
    failed = {c.get("name").split("[")[-1].rstrip("]"): c.find("failure").get("message")
              for c in cases if c.find("failure") is not None}
    assert set(failed) == {"c0", "c9"}
    assert failed["c9"].startswith("missing from the run")
    assert "err_own 1.00e-09 > 1.00e-10" in failed["c0"]


def test_markdown_lists_failing_cells_first(make_row):
    md = to_markdown(_mixed_result(make_row))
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


# -- a baseline that lost rows is refused, not compared on what is left (issue 15.2) ---------
def test_truncated_legacy_baseline_is_malformed_not_a_pass(tmp_path, make_row):
    """The issue's case: ``head -c`` of a trailer-less baseline ends in a half-written row."""
    good = write_baseline(_table(_rows(make_row)), tmp_path / "good.csv")
    legacy = good.read_text().splitlines(keepends=True)[:-1]  # as older versions wrote it
    cut = tmp_path / "cut.csv"
    cut.write_text("".join(legacy)[: len(legacy[0]) + len(legacy[1]) + 40])
    with pytest.raises(InvalidBaseline, match=r"cut.csv: line 3 has no algorithm, alpha, "
                                              r"cell_id, status: a truncated or hand-edited"):
        read_baseline(cut)


def test_baseline_rows_lost_at_a_line_boundary_are_detected(tmp_path, make_row):
    good = write_baseline(_table(_rows(make_row)), tmp_path / "good.csv")
    lines = good.read_text().splitlines(keepends=True)
    (tmp_path / "head.csv").write_text("".join(lines[:3]))  # header + 2 rows, no trailer
    with pytest.raises(InvalidBaseline, match="has no trailer line .* it may be truncated"):
        read_baseline(tmp_path / "head.csv")
    (tmp_path / "short.csv").write_text("".join([*lines[:3], lines[-1]]))  # trailer kept
    with pytest.raises(InvalidBaseline, match="holds 2 rows but its trailer records 5 rows"):
        read_baseline(tmp_path / "short.csv")
    edited = good.read_text().replace("converged", "max_iter", 1)
    (tmp_path / "edited.csv").write_text(edited)
    with pytest.raises(InvalidBaseline, match="checksum does not match its trailer"):
        read_baseline(tmp_path / "edited.csv")
    (tmp_path / "bad.csv").write_text("".join([*lines[:-1], "# benchharness baseline: x\n"]))
    with pytest.raises(InvalidBaseline, match="trailer line is malformed"):
        read_baseline(tmp_path / "bad.csv")


def test_trailer_records_rows_checksum_and_the_case_text(tmp_path, make_row):
    run = _write_run(tmp_path / "r", _rows(make_row), case_text="seeds = 1\n")
    out = write_baseline(read_run(run), tmp_path / "b.csv")
    trailer = out.read_text().splitlines()[-1]
    assert trailer.startswith("# benchharness baseline: rows=5 sha256=")
    baseline = read_baseline(out)
    assert baseline.case_sha == read_run(run).case_sha is not None
    assert len(pd.read_csv(out, comment="#")) == 5  # pandas reads it, trailer skipped


def test_strict_fails_cells_the_baseline_lacks(make_row):
    rows = _rows(make_row)
    base, run = _table(rows[:2]), _table(rows)
    lenient = compare(base, run)
    assert lenient.exit_code == 0 and len(lenient.new) == 3
    assert "passed: no regression in 2 cells compared (3 not in the baseline)" in \
        to_markdown(lenient)
    strict = compare(base, run, strict=True)
    assert strict.exit_code == 1
    assert {c.cell.cell_id for c in strict.failed} == {"c2", "c3", "c4"}
    md = to_markdown(strict)
    assert "not in the baseline (strict: a cell the gate cannot vouch for)" in md
    junit = ET.fromstring(ET.tostring(to_junit(strict).getroot())).find("testsuite")
    assert (junit.get("failures"), junit.get("skipped")) == ("3", "0")
