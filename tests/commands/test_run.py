"""``python -m benchharness run``: end to end in subprocesses, kill and resume, bad cases.

``slow_fista`` below is a plugin (``test_run:slow_fista``): FISTA that takes its time, so
that a run can be killed while it goes; ``raising`` is one that fails. The subprocesses
find them through PYTHONPATH, this process through ``sys.path``.
"""

import io
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from benchharness.case import parse_case
from benchharness.cli import main
from benchharness.commands.display import PlainProgress
from benchharness.runner import run_case
from benchharness.store import RunFolder

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent


def slow_fista(problem, taus, *, max_iter, tol, references):
    """FISTA after a pause (for the kill test)."""
    from benchharness import algorithms

    time.sleep(0.5)
    return algorithms.get("fista").function(problem, taus, max_iter=max_iter, tol=tol,
                                            references=references)


def raising(problem, taus, *, max_iter, tol, references):
    """A solver that fails (for the exit-code test)."""
    raise RuntimeError("plugin exploded")


def _env(tmp_path):
    env = dict(os.environ)
    # the checkout under test first: an installed benchharness elsewhere must not answer
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), str(HERE), env.get("PYTHONPATH", "")])
    env["BENCHHARNESS_CACHE"] = str(tmp_path / "cache")
    return env


def _cli(args, *, cwd, env, timeout=600):
    return subprocess.run([sys.executable, "-m", "benchharness", "run", *args], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=timeout)


# -- end to end --------------------------------------------------------------------------------
@pytest.mark.slow
def test_default_case_end_to_end_and_again(tmp_path, values):
    env = _env(tmp_path)
    first = _cli([], cwd=tmp_path, env=env)  # no argument: the default case
    assert first.returncode == 0, first.stderr
    (run_dir,) = (tmp_path / "reports").glob("default-*")
    assert f"run folder: {run_dir}" in first.stdout
    assert "prods (sgm)" in first.stdout  # the summary table, in products by default
    folder = RunFolder(run_dir)
    assert folder.is_complete()
    for name in ("manifest.json", "results.parquet", "results.csv", "history.parquet",
                 "report.md", "report.html"):
        assert (run_dir / name).is_file(), name
    manifest = folder.read_manifest()
    assert manifest["case"] == "default" and manifest["status"] == "complete"
    df = pd.read_parquet(run_dir / "results.parquet")
    assert len(df) == manifest["cells"] == sum(manifest["counts"].values())
    assert {"array_imaging", "gaussian"} <= set(df["family"])
    assert {"gelma", "ista", "fista"} == set(df["algorithm"])
    # Again, from fresh truths and in two worker processes: the same values.
    env["BENCHHARNESS_CACHE"] = str(tmp_path / "cache-2")
    second = _cli(["default", "--jobs", "2", "--out", "again"], cwd=tmp_path, env=env)
    assert second.returncode == 0, second.stderr
    pd.testing.assert_frame_equal(values(pd.read_parquet(tmp_path / "again" / "results.parquet")),
                                  values(df))


def test_killed_run_resumes_to_the_uninterrupted_table(tmp_path, monkeypatch, small_case,
                                                       values):
    # The small case, its FISTA slowed down: 24 cells, among them 4 half-second batches.
    kill_case = small_case.replace("[algorithms.fista]", '[algorithms."test_run:slow_fista"]')
    case_file = tmp_path / "kill.toml"
    case_file.write_text(kill_case)
    env = _env(tmp_path)
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "benchharness", "run", str(case_file),
                             "--out", str(out)], cwd=tmp_path, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    cells = out / "cells"
    deadline = time.monotonic() + 300
    while len(list(cells.glob("*.json"))) < 4:
        assert proc.poll() is None, proc.stderr.read().decode()
        assert time.monotonic() < deadline, "no cell finished in time"
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    finished = len(list(cells.glob("*.json")))
    total = 2 * 2 * 6
    assert 4 <= finished < total  # killed mid-run
    assert RunFolder(out).read_manifest()["status"] == "running"
    assert not (out / "results.parquet").exists()

    resumed = _cli(["--resume", str(out)], cwd=tmp_path, env=env)
    assert resumed.returncode == 0, resumed.stderr
    df = pd.read_parquet(out / "results.parquet")
    assert len(df) == total and df["cell_id"].is_unique
    assert RunFolder(out).read_manifest()["status"] == "complete"

    monkeypatch.syspath_prepend(str(HERE))
    monkeypatch.setenv("BENCHHARNESS_CACHE", env["BENCHHARNESS_CACHE"])
    case = parse_case(kill_case, name="kill", source="kill.toml", base_dir=tmp_path)
    whole = run_case(case, RunFolder(tmp_path / "whole"))
    pd.testing.assert_frame_equal(values(df), values(whole.results))


# -- failures and exit codes -------------------------------------------------------------------
FAILING_CASE = """
max_iter = 200
[[instances]]
family = "gaussian"
m = 20
n = 50
k = 3
[algorithms.gelma]
alpha = 2
[algorithms.boom]
function = "test_run:raising"
alpha = [0.1, 0.3]
"""


def test_failing_solver_is_a_row_and_fail_on_error_exits_1(tmp_path, monkeypatch, capsys):
    monkeypatch.syspath_prepend(str(HERE))
    monkeypatch.setenv("BENCHHARNESS_CACHE", str(tmp_path / "cache"))
    case_file = tmp_path / "failing.toml"
    case_file.write_text(FAILING_CASE)
    assert main(["run", str(case_file), "--out", str(tmp_path / "a")]) == 0
    out, err = capsys.readouterr()
    assert "2 cell(s) failed" in err and "run folder:" in out
    df = pd.read_parquet(tmp_path / "a" / "results.parquet")
    statuses = dict(zip(df["algorithm"].astype(str) + "@" + df["alpha"].astype(str),
                        df["status"], strict=True))
    assert statuses["boom@0.1"] == statuses["boom@0.3"] == "failed"
    assert statuses["gelma@2.0"] in ("converged", "max_iter")
    assert main(["run", str(case_file), "--out", str(tmp_path / "b"), "--fail-on-error"]) == 1


BASE = """
[[instances]]
family = "gaussian"
m = 20
n = 50
k = 3

[algorithms.gelma]
alpha = [2]
"""


@pytest.mark.parametrize(("text", "message"), [
    ("[[instances]\nfamily = 'x'", "malformed TOML: Expected ']]' at the end of an array "
                                   "declaration (at line 1"),
    ("colour = 'blue'\n" + BASE, "colour: unknown key"),
    (BASE + "[algorithms.fsta]\nalpha = 0.1\n", "algorithms.fsta: unknown algorithm 'fsta'"),
    ('max_iter = "lots"\n' + BASE, "max_iter: must be an integer, got 'lots'"),
    (BASE.replace("alpha = [2]", "alpha = []"), "algorithms.gelma.alpha: empty grid"),
    ("beta = [0.0, -0.05]\n" + BASE, "beta: each beta (noise level) must be >= 0, got -0.05"),
    (BASE.replace("gaussian", "gausian"), "instances[0].family: unknown instance family "
                                          "'gausian'"),
    (BASE.replace("k = 3", "kk = 3"), "instances[0].kk: family 'gaussian' has no parameter"),
    (BASE.replace("m = 20", 'm = "20"'), "instances[0].m: must be an integer, got '20'"),
    (BASE + '[[instances]]\nfamily = "from_file"\npath = "nowhere.npz"\n',
     "instances[1].path: no such data file"),
    (BASE.replace("m = 20", "m = 60"), "instances[0] (gaussian[k=3,m=60,n=50]): need m < n"),
    ("seeds = -2\n" + BASE, "seeds: a seed count must be >= 1, got -2"),
    (BASE + "foo = 1\n", "algorithms.gelma.foo: algorithm 'gelma' has no setting 'foo'"),
    (BASE.replace("m = 20", "m = 20\nsweep = { normalize = [] }"),
     "instances[0].sweep.normalize: empty grid"),
])
def test_bad_case_files_exit_2_naming_the_problem(tmp_path, capsys, text, message):
    case_file = tmp_path / "bad.toml"
    case_file.write_text(text)
    assert main(["run", str(case_file), "--out", str(tmp_path / "run")]) == 2
    out, err = capsys.readouterr()
    # one error line; at most the plan before it, when the case parsed and its instances
    # were being built (that can take a while, so the plan is printed first)
    *before, last = err.splitlines()
    assert last.startswith(f"error: {case_file}: ") and message in last
    assert before == [] or (before[0].startswith("case bad: ")
                            and all(b.startswith("  ") for b in before[1:]))
    assert not (tmp_path / "run").exists()  # nothing was started


def test_cli_errors_are_one_line_without_traceback(tmp_path):
    (tmp_path / "bad.toml").write_text("seeds = [\n")
    done = subprocess.run([sys.executable, "-m", "benchharness", "run", "bad.toml"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 2
    assert done.stderr.startswith("error: bad.toml: malformed TOML")
    assert "Traceback" not in done.stderr and done.stderr.count("\n") == 1


@pytest.mark.parametrize(("args", "message"), [
    (["nope"], "no case named 'nope'"),
    (["missing.toml"], "missing.toml: no such case file"),
    (["--resume", "nowhere"], "nowhere: not a run folder"),
    (["smoke", "--resume", "x"], "give no CASE and no --out"),
    (["--scheduler", "tcp://h:1", "--jobs", "2"], "--jobs counts local processes"),
    (["--jobs", "0"], "argument --jobs: must be a positive integer"),
    (["--cell-timeout", "-1"], "argument --cell-timeout: must be a positive number"),
    (["--dask", "remote"], "argument --dask: invalid choice"),
])
def test_bad_arguments_exit_2(tmp_path, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    try:
        code = main(["run", *args])
    except SystemExit as exc:  # argparse's own checks
        code = exc.code
    assert code == 2
    assert message in capsys.readouterr().err


def test_an_existing_run_folder_is_not_overwritten(tmp_path, capsys):
    RunFolder(tmp_path / "run").write_manifest({"status": "complete"})
    assert main(["run", "smoke", "--out", str(tmp_path / "run")]) == 2
    assert "already a run folder: finish it with --resume" in capsys.readouterr().err


# -- progress and summary ----------------------------------------------------------------------
def test_plain_progress_prints_periodic_lines():
    stream = io.StringIO()
    p = PlainProgress(every=3600, stream=stream)
    p.begin(total=20, done=4)
    for _ in range(8):
        p.started("gelma alpha=2 gaussian beta=0 seed=0")
        p.advance(2, "gelma alpha=2 gaussian beta=0 seed=0")
    p.end()
    lines = stream.getvalue().splitlines()
    assert lines[0] == "running 20 cells (4 already finished)"
    assert "finished gelma alpha=2" in lines[-1]
    assert lines[-1].startswith("[20/20 cells 100%]") and lines[-1].endswith("seed=0")
    assert 5 <= len(lines) <= 11  # a line per tenth of the cells, not one per cell
    assert all("eta" in line for line in lines[1:])


# -- the README's install draws the figures (issue 15.1) ---------------------------------------
def test_matplotlib_is_a_runtime_dependency_not_an_extra():
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = [d.split(">")[0].split("=")[0].split("[")[0].strip().lower()
             for d in project["dependencies"]]
    assert "matplotlib" in names  # `pip install -e .` (the README's command) draws figures


def test_run_without_matplotlib_says_so_on_the_console(tmp_path, monkeypatch, small_case, cli):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    monkeypatch.setenv("BENCHHARNESS_CACHE", str(tmp_path / "cache"))
    case_file = tmp_path / "small.toml"
    case_file.write_text(small_case)
    code, out, err = cli("run", case_file, "--out", tmp_path / "run")
    assert code == 0, err
    assert "warning: no figures drawn: matplotlib is not installed (pip install matplotlib" in err
    assert not (tmp_path / "run" / "figures").exists()


# -- a user's own data: measured (noisy, no b) and tall (issue 15.14) ---------------------------
def test_own_noisy_and_tall_data_run_and_the_report_says_why_bp_is_empty(tmp_path, monkeypatch,
                                                                          cli):
    import numpy as np

    monkeypatch.setenv("BENCHHARNESS_CACHE", str(tmp_path / "cache"))
    rng = np.random.default_rng(0)
    A = rng.standard_normal((60, 10))  # tall, like a regression data set
    x = np.zeros(10)
    x[[1, 4]] = [1.0, -2.0]
    np.savez(tmp_path / "tall.npz", A=A, y=A @ x + 0.05 * rng.standard_normal(60))
    case_file = tmp_path / "own.toml"
    case_file.write_text('max_iter = 2000\ntol = 1e-10\n[[instances]]\nfamily = "from_file"\n'
                         f'path = "{(tmp_path / "tall.npz").as_posix()}"\n'
                         "[algorithms.gelma]\nalpha = 2\n[algorithms.fista]\nalpha = 0.1\n")
    code, out, err = cli("run", case_file, "--out", tmp_path / "run")
    assert code == 0, err
    assert all(len(line) <= 80 for line in err.splitlines() if line.startswith(("note", "  ")))
    notes = " ".join(err.split())  # the notes are wrapped to 80 columns
    assert "note: Basis pursuit is infeasible on 2 of 2 cells" in notes
    assert "(m >= n) on 2 cells" in notes
    df = pd.read_parquet(tmp_path / "run" / "results.parquet").set_index("algorithm")
    assert set(df["bp_status"]) == {"infeasible"}
    assert df.loc["fista", "status"] == "converged" and df.loc["fista", "err_own"] < 1e-6
    assert df.loc["gelma", "err_own"] != df.loc["gelma", "err_own"]  # NaN: no x_bp
    report = (tmp_path / "run" / "report.md").read_text()
    assert "**Note.** Basis pursuit is infeasible on 2 of 2 cells" in report


# -- signals and pipes (issue 15.9) ------------------------------------------------------------
def _slow_case(tmp_path, small_case):
    case_file = tmp_path / "slow.toml"
    case_file.write_text(small_case.replace("[algorithms.fista]",
                                            '[algorithms."test_run:slow_fista"]'))
    return case_file


def _wait_for_cells(out, proc, n):
    deadline = time.monotonic() + 300
    while len(list((out / "cells").glob("*.json"))) < n:
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() < deadline, "no cell finished in time"
        time.sleep(0.05)


def test_sigterm_is_handled_as_ctrl_c_with_a_resume_hint(tmp_path, small_case):
    out = tmp_path / "termed"
    proc = subprocess.Popen([sys.executable, "-m", "benchharness", "run",
                             str(_slow_case(tmp_path, small_case)), "--out", str(out)],
                            cwd=tmp_path, env=_env(tmp_path), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    _wait_for_cells(out, proc, 4)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143
    assert "Traceback" not in err
    assert f"finish the run with: python -m benchharness run --resume {out}" in err
    assert "error: terminated (SIGTERM)" in err
    assert RunFolder(out).read_manifest()["status"] == "interrupted"


def test_resume_removes_the_temporaries_a_killed_run_left(tmp_path, small_case, cli,
                                                          monkeypatch):
    monkeypatch.setenv("BENCHHARNESS_CACHE", str(tmp_path / "cache"))
    case_file = tmp_path / "small.toml"
    case_file.write_text(small_case)
    out = tmp_path / "run"
    assert cli("run", case_file, "--out", out)[0] == 0
    folder = RunFolder(out)
    victim = sorted((out / "cells").glob("*.json"))[0]
    victim.unlink()  # a cell that was being written when the run was killed (kill -9) ...
    stale = out / "cells" / f".{victim.name}.k2j4x9.tmp"  # ... leaves atomic_write's temporary
    stale.write_text('{"cell_id": "half')
    folder.write_manifest({**folder.read_manifest(), "status": "running"})
    code, _, err = cli("run", "--resume", out)
    assert code == 0, err
    assert "removed 1 half-written temporary file(s)" in err
    assert not stale.exists() and not list(out.rglob("*.tmp"))
    assert victim.exists() and folder.is_complete()


@pytest.mark.slow  # a whole run in a subprocess, paced to outlast its reader
@pytest.mark.parametrize("merge_stderr", [False, True], ids=["stdout", "stdout+stderr"])
def test_a_run_whose_reader_goes_away_finishes_quietly(tmp_path, small_case, merge_stderr):
    """``run | head -2`` and ``run 2>&1 | head -2``: no traceback, the run completes."""
    out = tmp_path / "piped"
    proc = subprocess.Popen([sys.executable, "-m", "benchharness", "run",
                             str(_slow_case(tmp_path, small_case)), "--out", str(out)],
                            cwd=tmp_path, env=_env(tmp_path), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT if merge_stderr else subprocess.PIPE,
                            text=True)
    if merge_stderr:
        proc.stdout.readline()  # "running 24 cells": then the reader goes away mid-run
        proc.stdout.close()
        err = ""
    else:
        _wait_for_cells(out, proc, 4)
        proc.stdout.close()  # before the summary table is printed
        err = proc.stderr.read()
    assert proc.wait(timeout=300) == 0
    assert "Traceback" not in err and "BrokenPipeError" not in err
    assert RunFolder(out).is_complete()
    assert (out / "report.md").is_file()  # written after the (lost) summary


def test_trivial_lasso_cells_are_warned_and_marked_in_the_report(tmp_path, monkeypatch,
                                                                 small_case, cli):
    monkeypatch.setenv("BENCHHARNESS_CACHE", str(tmp_path / "cache"))
    case_file = tmp_path / "trivial.toml"
    case_file.write_text(small_case.replace("seeds = 2", "seeds = 1").replace(
        "[algorithms.ista]\nalpha = [0.05, 0.2]", "[algorithms.ista]\nalpha = [0.05, 1.5]"))
    code, out, err = cli("run", case_file, "--out", tmp_path / "run")
    assert code == 0, err
    assert "warning: " in err and "algorithms.ista.alpha = 1.5: at alpha >= 1" in err
    df = pd.read_parquet(tmp_path / "run" / "results.parquet")
    trivial = df[df["alpha"] == 1.5]
    assert (trivial["iterations"] <= 1).all() and trivial["solved"].all()  # the silent "success"
    report = (tmp_path / "run" / "report.md").read_text()
    assert "**Note.** Trivial cells: 2 cells solve LASSO at alpha >= 1 (ista alpha=1.5)" in report


# -- progress that tells the truth (issue 15.5) --------------------------------------------------
def test_eta_weighs_cells_by_expected_work_and_names_what_runs(monkeypatch):
    from benchharness.commands import display

    clock = [0.0]
    monkeypatch.setattr(display.time, "monotonic", lambda: clock[0])
    stream = io.StringIO()
    p = PlainProgress(every=5, stream=stream)
    # 2 cells: a small one (work 10) and a big one (work 90)
    p.begin(total=2, done=0, plan="1 problem: truths 1 BP", work=100.0, work_done=0.0)
    assert stream.getvalue() == "running 2 cells; 1 problem: truths 1 BP\n"
    p.started("truths gaussian[m=20,n=50] beta=0 seed=0")
    clock[0] = 6.0
    p.started("gelma alpha=2 gaussian[m=20,n=50] beta=0 seed=0")  # a line every 5 s
    assert stream.getvalue().splitlines()[-1].endswith(
        "| running gelma alpha=2 gaussian[m=20,n=50] beta=0 seed=0 (+1 more)")
    p.advance(0, "truths gaussian[m=20,n=50] beta=0 seed=0")  # truths known: no cells
    clock[0] = 10.0
    p.advance(1, "gelma alpha=2 gaussian[m=20,n=50] beta=0 seed=0", work=10.0)
    last = stream.getvalue().splitlines()[-1]
    # 10 s for a tenth of the work: 90 s to go (counting cells would say 10 s)
    assert last.startswith("[1/2 cells  50%] elapsed 0:10 eta 1:30 |")


def test_run_prints_its_plan_in_80_columns_before_it_builds_anything(tmp_path, monkeypatch,
                                                                     small_case, cli):
    monkeypatch.setenv("BENCHHARNESS_CACHE", str(tmp_path / "cache"))
    case_file = tmp_path / "small.toml"
    case_file.write_text(small_case)
    code, _, err = cli("run", case_file, "--out", tmp_path / "run")
    assert code == 0, err
    lines = err.splitlines()
    assert lines[:2] == [
        "case small: 24 cells, 1 instance configuration, methods gelma, ista, fista;",
        "  building the instances ..."]
    assert all(len(line) <= 80 for line in lines[:2])
    # the truth cache it used is in the manifest and the report, not on screen
    report = (tmp_path / "run" / "report.md").read_text()
    cache = re.escape(str(tmp_path / "cache"))
    assert re.search(rf"^\| truth_cache +\| {cache} +\|$", report, re.M)
    lines = lines[1:]
    # 4 BP truths and 8 LASSO ones (2 taus of ISTA and FISTA), none in the fresh cache
    assert lines[1] == ("running 24 cells; 4 problems, truths: 0 cached, 12 to compute; then 12 "
                        "batches of methods")


# -- resuming a complete run; one truth cache per user (issue 15.13) ----------------------------
def test_resuming_a_complete_run_says_so_and_stops(tmp_path, monkeypatch, small_case, cli):
    monkeypatch.setenv("BENCHHARNESS_CACHE", str(tmp_path / "cache"))
    case_file = tmp_path / "small.toml"
    case_file.write_text(small_case)
    out = tmp_path / "run"
    assert cli("run", case_file, "--out", out)[0] == 0
    report = out / "report.md"
    before = report.stat().st_mtime_ns
    code, stdout, err = cli("run", "--resume", out)
    assert code == 0 and "running" not in err
    assert stdout.startswith(f"{out} is already complete (24 cells): nothing to run")
    assert report.stat().st_mtime_ns == before  # not rewritten
    code, stdout, _ = cli("run", "--resume", out, "--report")
    assert code == 0 and "rewrote its report" in stdout
    assert report.stat().st_mtime_ns != before


def test_the_default_truth_cache_is_per_user_not_per_out_folder(tmp_path, monkeypatch):
    from benchharness.runner import cache_dir

    monkeypatch.delenv("BENCHHARNESS_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setattr(sys, "platform", "linux")
    case = parse_case("[[instances]]\nfamily = 'gaussian'\n[algorithms.gelma]\nalpha = 2\n",
                      name="c", source="c.toml", base_dir=tmp_path)
    here = cache_dir(case, RunFolder(tmp_path / "reports" / "c-1"))
    there = cache_dir(case, RunFolder(tmp_path / "elsewhere" / "deep" / "c-2"))
    assert here == there == str(tmp_path / "xdg" / "benchharness" / "truths")


def test_a_truth_that_is_not_certified_says_why_in_its_rows(tmp_path, cli):
    """Noisy data on the paper's rank-63 imaging matrix: BP is infeasible, and the rows
    carry the truth's reason (the error column is the method's, and was the only text:
    a truth that failed left none anywhere in the run folder)."""
    import benchharness as bh

    case = tmp_path / "noisy.toml"
    case.write_text('seeds = 1\nbeta = 0.1\nmax_iter = 20\n[[instances]]\n'
                    'family = "array_imaging"\npreset = "fig1_four"\n'
                    '[algorithms.gelma]\nalpha = [2]\n')
    code, _, _ = cli("run", case, "--out", tmp_path / "run")
    assert code == 0
    row = bh.load(tmp_path / "run").iloc[0]
    assert row["truth_status"] == "infeasible" and row["error"] == ""
    assert row["truth_error"].startswith("numerically infeasible: y has a relative component")
