"""The judgement: each difference from the baseline flagged for exactly its reason."""

import dataclasses
import math
import xml.etree.ElementTree as ET

import pytest

from benchharness.compare import (
    Thresholds,
    compare,
    read_baseline,
    read_run,
    to_markdown,
    write_baseline,
)
from benchharness.compare.gate import CellRef
from benchharness.compare.render import to_junit
from benchharness.errors import InvalidBaseline
from benchharness.schema import iters_own_col

I4, I8 = iters_own_col(1e-4), iters_own_col(1e-8)
NAN = math.nan

def test_run_compared_with_itself_finds_nothing(gate, run_dir):
    result = compare(read_baseline(run_dir), read_run(run_dir))
    assert result.exit_code == 0
    assert len(result.matched) == len(gate.CELLS)
    assert [c.findings for c in result.cells] == [()] * len(gate.CELLS)
    assert not result.missing and not result.new and not result.rematched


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
def test_better_baseline_flags_exactly_the_edited_cell(gate, tmp_path, cell, edit, expected,
                                                       text):
    run = gate.side(gate.rows())
    better = [{**row, **edit} if row["cell_id"] == cell else row for row in gate.rows()]
    csv = write_baseline(gate.side(better), tmp_path / "hand.csv")
    result = compare(read_baseline(csv), run)
    assert result.exit_code == 1
    assert gate.flagged(result) == {cell: expected}
    assert text in to_markdown(result)
    assert not result.improved


def test_cell_missing_from_the_run_is_a_regression_and_new_ones_are_not(gate, make_row, tmp_path):
    rows = gate.rows()
    gone = make_row(cell_id="c9", alpha=9.0)
    extra = make_row(cell_id="c8", alpha=8.0)
    result = compare(gate.side([*rows, gone]), gate.side([*rows, extra]))
    assert result.exit_code == 1
    assert gate.flagged(result) == {"c9": [("missing", "cell_id")]}
    assert [c.cell.cell_id for c in result.missing] == ["c9"]
    assert [c.cell.cell_id for c in result.new] == ["c8"]
    assert compare(gate.side(rows), gate.side([*rows, extra])).exit_code == 0  # new never fails


def test_worse_baseline_lists_improvements_and_passes(gate):
    run = gate.rows()
    base = gate.rows(cells={
        **gate.CELLS,
        "c0": {**gate.CELLS["c0"], "err_own": 1e-6, I4: 300.0, "truth_status": "solved_unverified"},
        "c2": {**gate.CELLS["c2"], "status": "converged"},  # a regression, to see both at once
        "c4": {**gate.CELLS["c4"], "status": "max_iter"},
    })
    run[4]["status"] = "converged"  # c4 converges now
    result = compare(gate.side(base), gate.side(run))
    assert result.exit_code == 1
    assert gate.flagged(result) == {"c2": [("status", "status")]}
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
def test_err_own_bounds(gate, make_row, base, run, flagged):
    result = compare(gate.side([make_row(err_own=base)]), gate.side([make_row(err_own=run)]))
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
def test_iteration_bounds(gate, make_row, base, run, flagged):
    result = compare(gate.side([make_row(**{I4: base})]), gate.side([make_row(**{I4: run})]))
    assert bool(result.failed) is flagged


THRESHOLDS = [Thresholds(), Thresholds(iter_share=0.0, iter_slack=0),
              Thresholds(iter_share=0.25, iter_slack=5), Thresholds(err_factor=1.0, err_floor=0.0)]


@pytest.mark.parametrize("t", THRESHOLDS, ids=["defaults", "zero-slack", "loose", "tight-err"])
@pytest.mark.parametrize("base", [3.0, 100.0, 1234.0])
def test_iterations_at_the_computed_limit_pass_and_past_its_round_off_fail(gate, make_row, t,
                                                                          base):
    """The limit itself (computed, as the gate computes it) is allowed; a value past it by
    more than the round-off of forming it is not."""
    limit = t.iter_limit(base)

    def judged(run):
        return compare(gate.side([make_row(**{I4: base})]), gate.side([make_row(**{I4: run})]),
                       t)

    at = judged(limit)
    assert at.exit_code == 0 and not at.improved
    above = judged(_past(limit))
    assert above.exit_code == 1
    assert [(f.check, f.limit) for f in above.failed[0].findings] == [("iters", limit)]
    # the mirror image: a baseline at the run's limit is no improvement, one past it is
    assert not compare(gate.side([make_row(**{I4: limit})]), gate.side([make_row(**{I4: base})]),
                       t).improved
    assert compare(gate.side([make_row(**{I4: _past(limit)})]),
                   gate.side([make_row(**{I4: base})]), t).improved


@pytest.mark.parametrize("t", THRESHOLDS, ids=["defaults", "zero-slack", "loose", "tight-err"])
@pytest.mark.parametrize("base", [1e-13, 3e-9, 0.25])
def test_err_own_at_the_computed_limit_passes_and_past_its_round_off_fails(gate, make_row, t,
                                                                          base):
    limit = t.err_limit(base)
    at = compare(gate.side([make_row(err_own=base)]), gate.side([make_row(err_own=limit)]), t)
    assert at.exit_code == 0
    above = compare(gate.side([make_row(err_own=base)]),
                    gate.side([make_row(err_own=_past(limit))]), t)
    assert [(f.check, f.limit) for f in above.failed[0].findings] == [("err_own", limit)]


def _past(limit):
    """Past a limit by more than the round-off of forming it (a few tens of ulps)."""
    return limit * (1 + 1e-13)


def test_values_at_the_bounds_as_written_pass(gate, make_row):
    """A bound as the docs write it, 100 + 15 % + 11 = 126 and 10 x 3.188...e-04, is not
    crossed by 126 and 3.188...e-03, though 100 * 1.15 + 11 and 10 * b are below them in
    binary; 127 and a larger error are, and the reason line tells value and limit apart."""
    t = Thresholds(iter_share=0.15, iter_slack=11)
    assert t.iter_limit(100.0) < 126.0  # 125.99999999999999
    for run, failed in ((126.0, False), (127.0, True)):
        result = compare(gate.side([make_row(**{I4: 100.0})]),
                         gate.side([make_row(**{I4: run})]), t)
        assert bool(result.failed) is failed
    b, r = 0.0003188792560221682, 0.003188792560221682
    assert 10.0 * b < r
    assert compare(gate.side([make_row(err_own=b)]), gate.side([make_row(err_own=r)])
                   ).exit_code == 0
    worse = compare(gate.side([make_row(err_own=b)]), gate.side([make_row(err_own=r * 1.001)]))
    line = to_markdown(worse)
    assert "err_own 3.19198e-03 > 3.18879e-03 = max(10 x baseline 3.19e-04" in line


def test_with_zero_slack_two_identical_runs_are_no_regression(gate):
    """iter_share = 0 and iter_slack = 0 make the limit the baseline itself: equal passes."""
    t = Thresholds(iter_share=0.0, iter_slack=0, err_factor=1.0, err_floor=0.0)
    rows = gate.rows()
    result = compare(gate.side(rows), gate.side([dict(r) for r in rows]), t)
    assert result.exit_code == 0 and not result.improved


def test_time_at_the_computed_limit_passes_and_above_fails(gate, make_row):
    t = Thresholds(gate_time=2.0)
    for base in (0.01, 0.5):  # below and above the floor of 0.05 s
        limit = t.time_limit(base)
        assert limit == 2.0 * max(base, 0.05)
        at = compare(gate.side([make_row(seconds_algorithm=base)]),
                     gate.side([make_row(seconds_algorithm=limit)]), t)
        assert at.exit_code == 0
        above = compare(gate.side([make_row(seconds_algorithm=base)]),
                        gate.side([make_row(seconds_algorithm=_past(limit))]), t)
        assert [f.check for f in above.failed[0].findings] == ["time"]


def _plain(finding):
    """A Finding as a tuple with NaN spelled out (NaN != NaN would hide a value)."""
    return tuple("nan" if isinstance(v, float) and math.isnan(v) else v
                 for v in dataclasses.astuple(finding))


FINDINGS = {
    "err worse": ({"err_own": 1e-9}, {"err_own": 1e-7},
                  ("err_own", True, "err_own", 1e-9, 1e-7, 1e-8)),
    "err lost": ({"err_own": 1e-9}, {"err_own": NAN},
                 ("err_own", True, "err_own", 1e-9, "nan", None)),
    "err better": ({"err_own": 1e-7}, {"err_own": 1e-9},
                   ("err_own", False, "err_own", 1e-7, 1e-9, None)),
    "iters worse": ({I4: 100.0}, {I4: 200.0}, ("iters", True, I4, 100.0, 200.0, "computed")),
    "iters better": ({I4: 200.0}, {I4: 100.0}, ("iters", False, I4, 200.0, 100.0, None)),
    "reach lost": ({I4: 100.0}, {I4: NAN}, ("reach", True, I4, 100.0, "nan", None)),
    "reach gained": ({I4: NAN}, {I4: 100.0}, ("reach", False, I4, "nan", 100.0, None)),
    "status worse": ({}, {"status": "max_iter"},
                     ("status", True, "status", "converged", "max_iter", None)),
    "status better": ({"status": "max_iter"}, {},
                      ("status", False, "status", "max_iter", "converged", None)),
    "truth worse": ({}, {"truth_status": "solved_unverified"},
                    ("truth_status", True, "truth_status", "certified", "solved_unverified",
                     None)),
    "truth better": ({"truth_status": "disagreement"}, {},
                     ("truth_status", False, "truth_status", "disagreement", "certified", None)),
    "time worse": ({"seconds_algorithm": 0.5}, {"seconds_algorithm": 2.0},
                   ("time", True, "seconds_algorithm", 0.5, 2.0, 1.0)),
}


@pytest.mark.parametrize(("base", "run", "expected"), FINDINGS.values(), ids=FINDINGS)
def test_each_finding_carries_its_check_column_values_and_bound(gate, make_row, base, run,
                                                                expected):
    """The data a reason is rendered from: which check, which column, both values, the bound."""
    t = Thresholds(gate_time=2.0)
    result = compare(gate.side([make_row(**base)]), gate.side([make_row(**run)]), t)
    [cell] = result.cells
    got = [_plain(f) for f in cell.findings]
    if expected[0] == "iters" and expected[1]:  # the limit as the gate computes it
        expected = (*expected[:5], t.iter_limit(100.0))
    assert got == [expected]


def test_an_ambiguous_key_leaves_the_cells_matched_before_it(gate, make_row):
    """Two baseline cells and two run cells share a key: neither pair is guessed, and the
    cell matched by its id stays matched."""
    base = [make_row(cell_id="c0", seconds_algorithm=0.25),
            make_row(cell_id="c1", seed=5, seconds_algorithm=0.5),
            make_row(cell_id="c2", seed=5)]
    run = [make_row(cell_id="c0"), make_row(cell_id="c3", seed=5, seconds_algorithm=0.75),
           make_row(cell_id="c4", seed=5)]
    result = compare(gate.side(base), gate.side(run), strict=True)
    by_id = {c.cell.cell_id: c for c in result.cells}
    assert sorted(by_id) == ["c0", "c1", "c2", "c3", "c4"]
    matched = by_id["c0"]
    assert (matched.presence, matched.matched_by, matched.baseline_id) == ("matched", "cell_id",
                                                                          "c0")
    assert (matched.seconds_baseline, matched.seconds_run) == (0.25, 0.01)
    missing = by_id["c1"]
    assert (missing.presence, missing.matched_by, missing.baseline_id) == ("missing", None, "c1")
    assert [_plain(f) for f in missing.findings] == [("missing", True, "cell_id", "c1", None,
                                                      None)]
    assert missing.seconds_baseline == 0.5 and math.isnan(missing.seconds_run)
    new = by_id["c3"]
    assert (new.presence, new.baseline_id) == ("new", None)
    assert [_plain(f) for f in new.findings] == [("new", True, "cell_id", None, "c3", None)]
    assert math.isnan(new.seconds_baseline) and new.seconds_run == 0.75
    assert not compare(gate.side(base), gate.side(run), strict=False).cells[-1].findings


def test_a_cell_is_named_by_its_key_columns_and_the_run_by_its_side(gate, make_row):
    row = make_row(cell_id="c9", family="bernoulli", instance="bernoulli[m=20,n=50]", seed=3,
                   beta=0.05, algorithm="fista", alpha=0.1)
    result = compare(gate.side([row]), gate.side([row]))
    assert result.cells[0].cell == CellRef("c9", "bernoulli", "bernoulli[m=20,n=50]", 3, 0.05,
                                           "fista", 0.1)
    assert result.run_complete is True and result.case == "hand"


def test_same_case_file_needs_the_same_known_case_text(gate, make_row):
    from benchharness.compare.gate import same_case_file

    side = gate.side([make_row()])
    known = dataclasses.replace(side, case_sha="a" * 64)
    assert same_case_file(known, known)
    assert not same_case_file(known, dataclasses.replace(side, case_sha="b" * 64))
    assert not same_case_file(side, side)  # unknown on both sides is not "the same"
    assert not same_case_file(side, known)


def test_round_off_differences_everywhere_never_flag(gate):
    base = gate.rows()
    run = [{**r, "err_own": r["err_own"] * (1 + 1e-14), "seconds_algorithm": 0.5} for r in base]
    for r in run:
        for col in (I4, I8):
            r[col] = r[col] * (1 + 1e-14)
    result = compare(gate.side(base), gate.side(run))
    assert result.exit_code == 0
    assert not result.improved


def test_timings_are_reported_and_gate_only_when_asked(gate, make_row):
    base = [make_row(cell_id="c0", seconds_algorithm=0.1),
            make_row(cell_id="c1", alpha=5.0, seconds_algorithm=0.001)]
    run = [make_row(cell_id="c0", seconds_algorithm=1.0),
           make_row(cell_id="c1", alpha=5.0, seconds_algorithm=0.1)]
    ungated = compare(gate.side(base), gate.side(run))
    assert ungated.exit_code == 0
    md = to_markdown(ungated)
    assert "baseline 0.101 s, run 1.1 s" in md and "do not gate" in md
    gated = compare(gate.side(base), gate.side(run), Thresholds(gate_time=3.0))
    # c1 grew x100 but stays under 3 x the 0.05 s floor
    assert gate.flagged(gated) == {"c0": [("time", "seconds_algorithm")]}


def test_cells_whose_id_changed_match_by_key(gate):
    rows = gate.rows()
    renamed = [{**r, "cell_id": "old-" + r["cell_id"]} for r in rows]
    result = compare(gate.side(renamed), gate.side(rows))
    assert result.exit_code == 0
    assert len(result.rematched) == len(rows)
    assert {c.baseline_id for c in result.rematched} == {"old-" + c for c in gate.CELLS}
    assert "Matched by key" in to_markdown(result)


def test_ambiguous_key_matches_nothing(gate, make_row):
    base = [make_row(cell_id="a1"), make_row(cell_id="a2")]  # same key, e.g. other max_iter
    run = [make_row(cell_id="b1")]
    result = compare(gate.side(base), gate.side(run))
    assert sorted(c.cell.cell_id for c in result.missing) == ["a1", "a2"]
    assert [c.cell.cell_id for c in result.new] == ["b1"]


def test_different_case_is_refused(gate):
    with pytest.raises(InvalidBaseline, match="of case 'other' but run mem is of case 'hand'"):
        compare(gate.side(gate.rows(case="other"), case="other"), gate.side(gate.rows()))


def test_strict_fails_cells_the_baseline_lacks(gate):
    rows = gate.rows()
    base, run = gate.side(rows[:2]), gate.side(rows)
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
