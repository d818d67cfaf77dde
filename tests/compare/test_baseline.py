"""Baseline files and run folders read as sides, baselines written, damaged files refused."""


import pandas as pd
import pytest

from benchharness.compare import (
    BASELINE_COLUMNS,
    compare,
    read_baseline,
    read_run,
    write_baseline,
)
from benchharness.compare.baseline import case_compare_table
from benchharness.errors import InvalidBaseline, InvalidCase, InvalidRun
from benchharness.schema import iters_own_col

I4, I8 = iters_own_col(1e-4), iters_own_col(1e-8)

def test_csv_baseline_round_trips_exactly(run_dir, tmp_path):
    out = write_baseline(read_run(run_dir), tmp_path / "baselines" / "hand.csv")
    assert out.read_text().splitlines()[0] == ",".join(BASELINE_COLUMNS)
    baseline, run = read_baseline(out), read_run(run_dir)
    pd.testing.assert_frame_equal(baseline.frame, run.frame)
    assert baseline.case == "hand"
    assert compare(baseline, run).exit_code == 0


def test_baseline_file_is_compact_text(gate, tmp_path):
    rows = gate.rows()
    rows[0].update(seconds_algorithm=0.0123456789, err_own=0.1 + 0.2)
    out = write_baseline(gate.side(rows), tmp_path / "hand.csv")
    raw = pd.read_csv(out, dtype=str, keep_default_na=False, comment="#").set_index("cell_id")
    assert raw.loc["c0", I8] == "250"  # whole iterations
    assert raw.loc["c4", I8] == ""  # never reached
    assert raw.loc["c0", "seconds_algorithm"] == "0.0123"  # three figures of a noisy timing
    assert float(raw.loc["c0", "err_own"]) == 0.1 + 0.2  # errors exactly
    assert list(raw.index) == ["c2", "c0", "c1", "c3", "c4"]  # by key: seed, then algorithm


def test_run_manifest_gives_the_compare_table(gate, tmp_path):
    # the runner stores the table raw under "compare" and the case text under "case_text"
    text = "[compare]\nerr_factor = 1000\niter_share = 0.5\n"
    table = {"err_factor": 1000, "iter_share": 0.5}
    stored = gate.write_run(tmp_path / "r", gate.rows(), case_text=text, compare=table)
    assert read_run(stored).compare_table == table
    assert case_compare_table({"case_text": text}, source="m") == table  # text only: parsed
    assert case_compare_table({"case": "hand"}, source="m") == {}
    with pytest.raises(InvalidCase, match="^m: the case text in its manifest"):
        case_compare_table({"case_text": "[compare\n"}, source="m")


def test_bad_baseline_files(gate, tmp_path, make_row):
    with pytest.raises(InvalidBaseline, match="no such file or run folder"):
        read_baseline(tmp_path / "nope.csv")
    good = write_baseline(gate.side(gate.rows()), tmp_path / "good.csv")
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


def test_baseline_needs_a_finished_run(gate, tmp_path):
    partial = gate.write_run(tmp_path / "partial", gate.rows(), status="running")
    table = read_run(partial)
    assert table.cells == len(gate.CELLS) and not table.complete
    with pytest.raises(InvalidRun, match="is not complete"):
        write_baseline(table, tmp_path / "b.csv")


# -- a baseline that lost rows is refused, not compared on what is left (issue 15.2) ---------
def test_truncated_legacy_baseline_is_malformed_not_a_pass(gate, tmp_path, make_row):
    """The issue's case: ``head -c`` of a trailer-less baseline ends in a half-written row."""
    good = write_baseline(gate.side(gate.rows()), tmp_path / "good.csv")
    legacy = good.read_text().splitlines(keepends=True)[:-1]  # as older versions wrote it
    cut = tmp_path / "cut.csv"
    cut.write_text("".join(legacy)[: len(legacy[0]) + len(legacy[1]) + 40])
    with pytest.raises(InvalidBaseline, match=r"cut.csv: line 3 has no algorithm, alpha, "
                                              r"cell_id, status: a truncated or hand-edited"):
        read_baseline(cut)


def test_baseline_rows_lost_at_a_line_boundary_are_detected(gate, tmp_path):
    good = write_baseline(gate.side(gate.rows()), tmp_path / "good.csv")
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


def test_trailer_records_rows_checksum_and_the_case_text(gate, tmp_path):
    run = gate.write_run(tmp_path / "r", gate.rows(), case_text="seeds = 1\n")
    out = write_baseline(read_run(run), tmp_path / "b.csv")
    trailer = out.read_text().splitlines()[-1]
    assert trailer.startswith("# benchharness baseline: rows=5 sha256=")
    baseline = read_baseline(out)
    assert baseline.case_sha == read_run(run).case_sha is not None
    assert len(pd.read_csv(out, comment="#")) == 5  # pandas reads it, trailer skipped


def test_cells_with_settings_are_a_baseline_and_compare(gate, tmp_path):
    """A run of methods off their defaults (``settings`` "dt=0.25", beside "" at the
    defaults) is read, written as a baseline and compared, from files as the CLI does."""
    rows = gate.rows()
    rows[0]["settings"] = "dt=0.25"
    rows[1]["settings"] = "dt=0.25, step_rule=whole_matrix"
    run = read_run(gate.write_run(tmp_path / "run", rows))
    assert dict(zip(run.frame["cell_id"], run.frame["settings"], strict=True)) == {
        r["cell_id"]: r["settings"] for r in rows}
    baseline = read_baseline(write_baseline(run, tmp_path / "hand.csv"))
    pd.testing.assert_frame_equal(baseline.frame, run.frame)
    assert compare(baseline, run).exit_code == 0


def test_a_baseline_file_matches_renamed_cells_by_key(gate, tmp_path):
    """Every cell's id changed (its max_iter, say): a baseline read from its file matches
    each by its key columns, "" settings and all, and nothing is missing or new."""
    rows = gate.rows()
    rows[0]["settings"] = "dt=0.25"
    baseline = read_baseline(write_baseline(gate.side(rows), tmp_path / "hand.csv"))
    renamed = [{**r, "cell_id": "new-" + r["cell_id"]} for r in rows]
    run = read_run(gate.write_run(tmp_path / "run", renamed))
    result = compare(baseline, run)
    assert result.exit_code == 0
    assert len(result.rematched) == len(rows)
    assert not result.missing and not result.new


def _noisy_rows(gate, sigmas, prefix=""):
    """The hand cells at beta = 0.05, each once per sigma (ids differ by sigma only)."""
    return [{**r, "beta": 0.05, "sigma": s, "cell_id": f"{prefix}{r['cell_id']}-{s:g}"}
            for r in gate.rows() for s in sigmas]


def test_sigma_is_a_key_a_changed_sigma_is_not_matched(gate, tmp_path):
    """Cells that differ only in sigma: a baseline at sigma 0.5 and 1 against a run at 0.5
    and 2 has the sigma-1 cells missing and the sigma-2 cells new, never one matched to
    the other; with every id changed (max_iter, say) each cell is matched by its key,
    sigma included."""
    base = read_baseline(write_baseline(read_run(gate.write_run(
        tmp_path / "b", _noisy_rows(gate, [0.5, 1.0]))), tmp_path / "noisy.csv"))
    assert sorted(set(base.frame["sigma"])) == ["0.5", "1.0"]
    other = compare(base, read_run(gate.write_run(tmp_path / "s", _noisy_rows(gate, [0.5, 2.0]))))
    assert not other.rematched
    assert {c.cell.cell_id.rsplit("-", 1)[1] for c in other.missing} == {"1"}
    assert {c.cell.cell_id.rsplit("-", 1)[1] for c in other.new} == {"2"}
    assert "sigma=1" in other.missing[0].cell.label
    renamed = compare(base, read_run(gate.write_run(
        tmp_path / "m", _noisy_rows(gate, [0.5, 1.0], prefix="new-"))))
    assert renamed.exit_code == 0 and not renamed.missing and not renamed.new
    assert len(renamed.rematched) == 2 * len(gate.CELLS)
    assert all(c.baseline_id.rsplit("-", 1)[1] == c.cell.cell_id.rsplit("-", 1)[1]
               for c in renamed.rematched)


def test_a_baseline_written_before_sigma_reads_as_noise_free_cells():
    """The committed smoke baseline has no sigma column (older files neither): its cells
    read with sigma empty, as a noise-free run's, and still pass its checksum."""
    from pathlib import Path

    smoke = read_baseline(Path(__file__).resolve().parents[2] / "reports" / "baselines"
                          / "smoke.csv")
    assert smoke.cells == 24 and set(smoke.frame["sigma"]) == {""}
