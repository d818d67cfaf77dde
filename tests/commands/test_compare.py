"""``python -m benchharness compare`` and ``baseline``: exit codes, outputs, bad inputs."""

import subprocess
import sys
import xml.etree.ElementTree as ET

import pandas as pd
import pytest

from benchharness.schema import iters_own_col
from benchharness.store import RunFolder

I3 = iters_own_col(1e-3)
CASE_TEXT = '[compare]\nerr_factor = 1000\n'


def _write_run(path, make_row, *, case="hand", manifest=None, extra=()):
    rows = [make_row(cell_id="c0", case=case, run=path.name),
            make_row(cell_id="c1", case=case, run=path.name, algorithm="fista", alpha=0.1,
                     own_truth="x_lasso"),
            make_row(cell_id="c2", case=case, run=path.name, seed=1),
            *extra]
    folder = RunFolder(path)
    for row in rows:
        folder.write_cell(row)
    folder.finalize()
    folder.write_manifest({"status": "complete", "case": case, **(manifest or {})})
    return path


@pytest.fixture
def run_dir(tmp_path, make_row):
    return _write_run(tmp_path / "run", make_row)


def _edited_baseline(run_dir, path, edits):
    """The run's results.csv (a valid baseline: it has every column), edited."""
    df = pd.read_csv(run_dir / "results.csv")
    for cell, column, value in edits:
        df.loc[df["cell_id"] == cell, column] = value
    df.to_csv(path, index=False)
    return path


def test_run_compared_with_itself_exits_0(cli, run_dir, monkeypatch):
    monkeypatch.delenv("GITHUB_STEP_SUMMARY", raising=False)
    code, out, err = cli("compare", run_dir, run_dir)
    assert (code, err) == (0, "")
    assert "passed: no regression in 3 cells" in out
    assert "### Regressions (0 cells)\n\nNone." in out


def test_baseline_file_round_trip_exits_0(cli, run_dir, tmp_path):
    csv = tmp_path / "baselines" / "hand.csv"
    code, out, _ = cli("baseline", run_dir, "--out", csv)
    assert code == 0 and f"wrote baseline {csv}: 3 cells of case 'hand'" in out
    assert cli("compare", csv, run_dir)[0] == 0


def test_regressions_exit_1_with_markdown_junit_and_step_summary(cli, run_dir, tmp_path,
                                                              monkeypatch):
    summary = tmp_path / "step-summary.md"
    summary.write_text("## tests passed\n")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    csv = _edited_baseline(run_dir, tmp_path / "hand.csv",
                           [("c0", "err_own", 1e-12), ("c2", I3, 50.0)])
    junit = tmp_path / "out" / "compare.xml"
    code, out, _ = cli("compare", csv, run_dir, "--junit", junit)
    assert code == 1
    regressions = out[out.index("### Regressions (2 cells)"):out.index("### Improvements")]
    assert "`c0`" in regressions and "`c2`" in regressions and "`c1`" not in regressions
    assert f"{I3} 100 > 57.0 = baseline 50 + 10% + 2" in regressions
    assert summary.read_text() == "## tests passed\n" + out.rstrip("\n") + "\n\n"
    suite = ET.parse(junit).getroot().find("testsuite")
    assert (suite.get("tests"), suite.get("failures")) == ("3", "2")
    failing = [c for c in suite.iter("testcase") if c.find("failure") is not None]
    assert sorted(c.get("name")[-3:-1] for c in failing) == ["c0", "c2"]


def test_thresholds_from_the_case_and_the_command_line(cli, tmp_path, make_row):
    run = _write_run(tmp_path / "run", make_row, manifest={"case_text": CASE_TEXT,
                                                            "compare": {"err_factor": 1000}})
    csv = _edited_baseline(run, tmp_path / "hand.csv", [("c0", "err_own", 1e-11)])
    code, out, _ = cli("compare", csv, run)  # x100 is within the case's x1000
    assert code == 0 and "err_factor=1000," in out
    code, out, _ = cli("compare", csv, run, "--err-factor", "10")  # the CLI wins
    assert code == 1 and "err_factor=10," in out


def test_time_gates_with_gate_time(cli, run_dir, tmp_path):
    csv = _edited_baseline(run_dir, tmp_path / "fast.csv", [("c0", "seconds_algorithm", 1e-3)])
    code, out, _ = cli("compare", csv, run_dir, "--gate-time", "1.5", "--time-floor", "0.001")
    assert code == 1 and "seconds_algorithm 0.01 s > 0.0015 s" in out


def test_update_accepts_the_run_as_the_new_baseline(cli, run_dir, tmp_path, make_row):
    old = _write_run(tmp_path / "old", make_row)
    df = pd.read_parquet(old / "results.parquet")
    df.loc[df["cell_id"] == "c0", "err_own"] = 1e-12  # the old run was better
    df.to_parquet(old / "results.parquet")
    csv = tmp_path / "hand.csv"
    assert cli("baseline", old, "--out", csv)[0] == 0
    assert cli("compare", csv, run_dir)[0] == 1
    code, out, _ = cli("compare", csv, run_dir, "--update")
    assert code == 0 and f"updated baseline {csv}: 3 cells" in out
    assert cli("compare", csv, run_dir)[0] == 0


def test_update_refuses_a_results_table_and_writes_nothing(cli, run_dir, tmp_path):
    """A run's results.csv read as a baseline is not replaced by --update: the 20
    columns of a baseline would overwrite the run's whole table."""
    table = run_dir / "results.csv"
    before = table.read_bytes()
    code, out, err = cli("compare", table, run_dir, "--update")
    assert code == 2 and out == ""
    assert err.startswith("error: --update replaces a baseline file, but ")
    assert "is a run's results table" in err and table.read_bytes() == before


@pytest.mark.parametrize("where", ["junit folder", "summary folder", "summary no folder"])
def test_an_output_that_cannot_be_written_is_one_error_line(cli, run_dir, tmp_path,
                                                            monkeypatch, where):
    """--junit naming a folder, $GITHUB_STEP_SUMMARY naming a folder or a path in no
    folder: exit 2 with one line naming it, before anything is written (no traceback;
    --junit's own folder is made when missing)."""
    monkeypatch.delenv("GITHUB_STEP_SUMMARY", raising=False)
    args = ["compare", run_dir, run_dir]
    if where == "junit folder":
        args += ["--junit", tmp_path]
        expected = f"error: --junit {tmp_path} is a folder"
    elif where == "summary folder":
        monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(tmp_path))
        args += ["--junit", tmp_path / "j.xml"]
        expected = f"error: $GITHUB_STEP_SUMMARY {tmp_path} is a folder"
    else:
        monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(tmp_path / "nope" / "s.md"))
        args += ["--junit", tmp_path / "j.xml"]
        expected = "error: $GITHUB_STEP_SUMMARY "
    code, out, err = cli(*args)
    assert code == 2 and out == "" and err.startswith(expected) and err.count("\n") == 1
    assert not (tmp_path / "j.xml").exists()


def _missing_baseline(capsys, tmp_path, make_row):
    run = _write_run(tmp_path / "run", make_row)
    return ["compare", tmp_path / "nope.csv", run], "nope.csv: no such file or run folder"


def _other_case(capsys, tmp_path, make_row):
    run = _write_run(tmp_path / "run", make_row)
    pd.read_csv(run / "results.csv").assign(case="other").to_csv(tmp_path / "other.csv")
    return ["compare", tmp_path / "other.csv", run], "is of case 'other' but run"


def _baseline_missing_columns(capsys, tmp_path, make_row):
    pd.DataFrame({"case": ["hand"], "cell_id": ["c0"]}).to_csv(tmp_path / "b.csv", index=False)
    run = _write_run(tmp_path / "run", make_row)
    return ["compare", tmp_path / "b.csv", run], "missing columns family, instance, seed"


def _run_missing_columns(capsys, tmp_path, make_row):
    run = _write_run(tmp_path / "run", make_row)
    df = pd.read_parquet(run / "results.parquet").drop(columns=["err_own"])
    df.to_parquet(run / "results.parquet")
    return (["compare", run / "results.csv", run],
            "not a benchharness results table: missing columns err_own")


def _missing_run(capsys, tmp_path, make_row):
    run = _write_run(tmp_path / "run", make_row)
    return ["compare", run, tmp_path / "nope"], f"run: {tmp_path / 'nope'}: no such run folder"


def _swapped_arguments(capsys, tmp_path, make_row):
    run = _write_run(tmp_path / "run", make_row)
    return ["compare", run, run / "results.csv"], "is a file; RUN is a run folder"


def _bad_case_compare_table(capsys, tmp_path, make_row):
    run = _write_run(tmp_path / "run", make_row, manifest={"compare": {"err_fator": 3}})
    return ["compare", run, run], "[compare]: unknown compare threshold 'err_fator'"


def _bad_option(capsys, tmp_path, make_row):
    run = _write_run(tmp_path / "run", make_row)
    return (["compare", run, run, "--err-factor", "0.5"],
            "argument --err-factor: compare threshold err_factor must be a number >= 1")


def _update_a_run_folder(capsys, tmp_path, make_row):
    run = _write_run(tmp_path / "run", make_row)
    return ["compare", run, run, "--update"], "--update writes a baseline file"


def _update_from_an_unfinished_run(capsys, tmp_path, make_row):
    from benchharness.compare import read_run, write_baseline

    run = _write_run(tmp_path / "run", make_row)
    csv = write_baseline(read_run(run), tmp_path / "hand.csv")
    RunFolder(run).write_manifest({"status": "running", "case": "hand"})
    return ["compare", csv, run, "--update"], "is not complete"


BAD_INPUTS = [_missing_baseline, _other_case, _baseline_missing_columns, _run_missing_columns,
              _missing_run, _swapped_arguments, _bad_case_compare_table, _bad_option,
              _update_a_run_folder, _update_from_an_unfinished_run]


@pytest.mark.parametrize("setup", BAD_INPUTS, ids=lambda f: f.__name__.strip("_"))
def test_bad_inputs_exit_2_with_one_clear_line(capsys, cli, tmp_path, make_row, setup):
    argv, message = setup(capsys, tmp_path, make_row)
    junit = tmp_path / "compare.xml"
    code, out, err = cli(*argv, "--junit", junit)
    assert code == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1
    assert message in err
    assert not junit.exists()


def test_baseline_refuses_an_unfinished_run(cli, tmp_path, make_row):
    run = _write_run(tmp_path / "run", make_row)
    RunFolder(run).write_manifest({"status": "running", "case": "hand"})
    code, _, err = cli("baseline", run, "--out", tmp_path / "b.csv")
    assert code == 2 and "is not complete" in err
    assert not (tmp_path / "b.csv").exists()


def test_module_entry_point_exit_status(capsys, run_dir, tmp_path):
    csv = _edited_baseline(run_dir, tmp_path / "hand.csv", [("c1", "err_own", 1e-13)])
    done = subprocess.run([sys.executable, "-m", "benchharness", "compare", str(csv),
                           str(run_dir)], capture_output=True, text=True)
    assert done.returncode == 1, done.stderr
    assert "FAILED: 1 of 3 cells regressed" in done.stdout


# -- issue 15.2: a truncated baseline fails closed; strict by default for the same case file ----
def test_truncated_baseline_exits_2(cli, run_dir, tmp_path):
    csv = tmp_path / "b.csv"
    assert cli("baseline", run_dir, "--out", csv)[0] == 0
    text = csv.read_text()
    row2 = text.index("\n", text.index("\n") + 1) + 1
    (tmp_path / "t.csv").write_text(text[: text.index('",', row2) + 6])  # cut after instance
    code, out, err = cli("compare", tmp_path / "t.csv", run_dir)
    assert (code, out) == (2, "")
    assert err.startswith("error: baseline ") and "line 3 has no" in err


def _same_and_changed(tmp_path, make_row):
    case_text = "seeds = 2\n"
    extra = [make_row(cell_id="c3", case="hand", seed=2)]
    base = _write_run(tmp_path / "base", make_row, manifest={"case_text": case_text})
    grown = _write_run(tmp_path / "grown", make_row, manifest={"case_text": case_text},
                       extra=extra)
    edited = _write_run(tmp_path / "edited", make_row, manifest={"case_text": "seeds = 3\n"},
                        extra=extra)
    return base, grown, edited


def test_same_case_file_is_strict_by_default(cli, tmp_path, make_row):
    base, grown, edited = _same_and_changed(tmp_path, make_row)
    csv = tmp_path / "b.csv"
    assert cli("baseline", base, "--out", csv)[0] == 0
    code, out, _ = cli("compare", csv, grown)  # same case text: a cell the baseline lacks
    assert code == 1 and "1 not in the baseline" in out and "strict" in out
    assert cli("compare", csv, grown, "--no-strict")[0] == 0
    code, out, _ = cli("compare", csv, edited)  # the case file changed: listed, not gated
    assert code == 0 and "passed: no regression in 3 cells compared (1 not in the baseline)" \
        in out
    assert cli("compare", csv, edited, "--strict")[0] == 1
