"""runner.run_case: a complete run folder, the same table from every executor, resume.

The in-process run of the small case is the reference the other executors, a second
run and a resumed run must reproduce (timings and the run's name aside).
"""

import json
import re

import pandas as pd
import pytest

from benchharness.runner import RunOptions, resume_case, run_case
from benchharness.store import RunFolder


@pytest.fixture(scope="module")
def reference(tmp_path_factory, make_case, small_case, cache):
    """The in-process run of the small case that the other executors must reproduce."""
    return run_case(make_case(small_case), RunFolder(tmp_path_factory.mktemp("reference") / "run"))


# -- in process --------------------------------------------------------------------------------
def test_in_process_run_writes_a_complete_folder(reference):
    folder = reference.folder
    df = reference.results
    assert len(df) == 24 and df["cell_id"].is_unique
    assert set(df["status"]) <= {"converged", "max_iter"}
    assert (df["truth_status"] == "certified").all()
    assert (df.loc[df["algorithm"] == "gelma", "lasso_status"] == "not_computed").all()
    assert set(df["own_truth"]) == {"x_bp", "x_lasso"}
    manifest = folder.read_manifest()
    assert manifest["status"] == "complete" and folder.is_complete()
    assert manifest["cells"] == 24 and sum(manifest["counts"].values()) == 24
    assert manifest["case"] == "small" and "[algorithms.fista]" in manifest["case_text"]
    assert manifest["packages"]["numpy"] and manifest["solvers"]["clarabel"]
    assert manifest["machine"]["cpu_count"] >= 1 and manifest["machine"]["blas"]
    assert manifest["started"] <= manifest["ended"]
    hist = pd.read_parquet(folder.path / "history.parquet")
    assert set(hist["cell_id"]) == set(df["cell_id"])
    for name in ("results.parquet", "results.csv"):
        assert (folder.path / name).is_file()
    # A LASSO method is judged against x_lasso(tau): FISTA gets there.
    fista = df[df["algorithm"] == "fista"]
    assert (fista["err_own"] < 1e-6).all()


def test_same_case_same_values(run, small_case, values, reference, cache):
    again = run(small_case)
    pd.testing.assert_frame_equal(values(again.results), values(reference.results))


# -- other executors ---------------------------------------------------------------------------
def test_two_local_processes_give_the_in_process_table(run, small_case, values, reference,
                                                       cache):
    par = run(small_case, options=RunOptions(jobs=2))
    assert par.folder.read_manifest()["options"]["executor"] == "processes"
    pd.testing.assert_frame_equal(values(par.results), values(reference.results))


def test_one_dask_round_trip_gives_the_in_process_rows(run, small_case, values, reference, cache):
    """A real scheduler and worker (in this process, one thread: seconds, not the slow
    test's two worker processes): the batches go out through the cluster and the rows
    come back equal to the in-process run's, cell by cell."""
    from distributed import LocalCluster

    one_problem = small_case.replace("seeds = 2", "seeds = [1]").replace("beta = [0.0, 0.05]",
                                                                         "beta = [0.05]")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        out = run(one_problem, options=RunOptions(scheduler=cluster.scheduler_address))
        assert cluster.scheduler.transition_counter > 0  # the work went through the scheduler
    assert out.folder.read_manifest()["options"]["executor"] == "dask"
    assert len(out.results) == 6
    mine = values(out.results)
    theirs = values(reference.results)
    theirs = theirs[theirs["cell_id"].isin(mine["cell_id"])].reset_index(drop=True)
    pd.testing.assert_frame_equal(mine, theirs)


@pytest.mark.slow
def test_a_dask_cluster_gives_the_in_process_table(run, small_case, values, reference, cache):
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        out = run(small_case, options=RunOptions(scheduler=cluster.scheduler_address))
    assert out.folder.read_manifest()["options"]["executor"] == "dask"
    pd.testing.assert_frame_equal(values(out.results), values(reference.results))


# -- durability --------------------------------------------------------------------------------
def test_resume_runs_only_the_missing_cells(run, small_case, values, reference, cache):
    folder = run(small_case).folder
    records = sorted(folder.cells_dir.glob("*.json"))
    removed = records[:5]
    for f in removed:
        f.unlink()
    kept = {f.name: f.stat().st_mtime_ns for f in records[5:]}
    again = run_case(resume_case(folder), folder, resume=True)
    assert again.ran == 5 and len(again.results) == 24
    assert {f.name: f.stat().st_mtime_ns for f in records[5:]} == kept  # not rewritten
    pd.testing.assert_frame_equal(values(again.results), values(reference.results))
    manifest = folder.read_manifest()
    assert manifest["status"] == "complete" and len(manifest["resumed"]) == 1


class _InterruptAfter:
    """A progress display whose user presses Ctrl-C after ``n`` cells."""

    def __init__(self, n):
        self.n, self.seen = n, 0

    def begin(self, total, done, **plan):
        pass

    def started(self, label):
        pass

    def advance(self, cells, label, work=0.0):
        self.seen += cells
        if self.seen >= self.n:
            raise KeyboardInterrupt

    def end(self):
        pass


def test_an_interrupted_run_keeps_its_cells_and_says_so(tmp_path, make_case, small_case, cache):
    folder = RunFolder(tmp_path / "run")
    with pytest.raises(KeyboardInterrupt):
        run_case(make_case(small_case), folder, progress=_InterruptAfter(4))
    manifest = folder.read_manifest()
    assert manifest["status"] == "interrupted"
    assert sum(manifest["counts"].values()) == len(folder.finished_rows()) >= 4
    assert not (folder.path / "results.parquet").exists()
    rest = run_case(resume_case(folder), folder, resume=True)
    assert len(rest.results) == 24 and rest.ran == 24 - sum(manifest["counts"].values())


def test_each_cell_record_is_a_complete_row(reference):
    for f in reference.folder.cells_dir.glob("*.json"):
        row = json.loads(f.read_text())
        assert row["cell_id"] == f.stem and row["run"] == reference.folder.name
        assert (f.parent / f"{f.stem}.history.parquet").is_file()


def test_a_settings_sweep_runs_each_setting_and_the_report_shows_default_and_tuned(
        run, cache):
    from benchharness import load
    from benchharness.tables import tuned_table

    summary = run("""
    [[instances]]
    family = "gaussian"
    m = 30
    n = 90
    k = 3
    [algorithms.gelma]
    alpha = [2, 20]
    max_iter = 3000
    step_rule = ["default", "whole_matrix"]
    [algorithms.ista]
    alpha = 0.1
    """)
    df = load(summary.folder.path)
    assert sorted(set(df["settings"])) == ["", "step_rule=whole_matrix"]
    assert df.groupby(["algorithm", "settings"], observed=True).size().to_dict() == {
        ("gelma", ""): 2, ("gelma", "step_rule=whole_matrix"): 2, ("ista", ""): 1}
    assert df["solved"].all()
    table = tuned_table(df)
    shown = table.data.reset_index()
    gelma = shown[shown["algorithm"] == "gelma"]
    # the support rule (the default) needs fewer iterations than the whole-matrix rule
    assert gelma[["role", "settings"]].values.tolist() == [["default", "defaults"],
                                                           ["tuned", "defaults"]]
    assert gelma["default / tuned"].tolist() == [1.0, 1.0]
    assert set(shown["algorithm"]) == {"gelma"}  # ista ran one setting


def test_a_sigma_sweep_judges_every_method_against_x_bpdn_on_noisy_cells(run, cache):
    """sigma in noise units: one run of each method per alpha, one row per sigma, each
    judged against the BPDN truth at sigma * beta ||A x_true|| (recomputed here)."""
    import numpy as np

    import benchharness as bh
    from benchharness import load
    from benchharness.report import write_reports
    from benchharness.tables import accuracy_tables

    summary = run("""
    seeds = 1
    beta = [0.0, 0.05]
    sigma = [0.5, 1.0]
    [[instances]]
    family = "gaussian"
    m = 30
    n = 90
    k = 3
    [algorithms.gelma]
    alpha = 2
    max_iter = 2000
    [algorithms.fista]
    alpha = [0.01, 0.1]
    max_iter = 2000
    """)
    df = load(summary.folder.path)
    clean, noisy = df[df["beta"] == 0], df[df["beta"] > 0]
    assert clean["sigma"].isna().all() and (clean["bpdn_status"] == "not_computed").all()
    assert clean["err_x_bpdn"].isna().all() and not clean["has_x_bpdn"].any()
    assert len(clean) == 3 and len(noisy) == 6  # the noisy cells once per sigma
    assert sorted(set(noisy["sigma"])) == [0.5, 1.0]
    assert (noisy["bpdn_status"] == "certified").all() and noisy["has_x_bpdn"].all()
    # the sigma rows of one method and alpha share its run, not their BPDN error
    for _, g in noisy.groupby(["algorithm", "alpha"], observed=True):
        assert g["err_x_lasso" if g["algorithm"].iloc[0] == "fista" else "err_x_bp"].nunique() == 1
        assert g["err_x_bpdn"].nunique() == 2
    # the truth behind err_x_bpdn: BPDN at sigma * beta ||b||, not at the per-entry level
    p = bh.instances.make("gaussian", seed=0, m=30, n=90, k=3, beta=0.05)
    unit = 0.05 * np.linalg.norm(p.b)
    x_bpdn = bh.truth.bpdn(p, unit, cache=False).x
    assert np.linalg.norm(p.A @ x_bpdn - p.y) == pytest.approx(unit, rel=1e-10)
    cell = noisy[(noisy["algorithm"] == "gelma") & (noisy["sigma"] == 1.0)].iloc[0]
    x = np.load(summary.folder.cells_dir / f"{cell['cell_id']}.x.npy")
    assert cell["err_x_bpdn"] == pytest.approx(
        np.linalg.norm(x - x_bpdn) / np.linalg.norm(x_bpdn), rel=1e-9)
    wrong = bh.truth.bpdn(p, unit / np.sqrt(p.m), cache=False).x  # the per-entry level
    assert cell["err_x_bpdn"] != pytest.approx(
        np.linalg.norm(x - wrong) / np.linalg.norm(wrong), rel=1e-3)
    # the report's accuracy tables: x_bpdn with rows sigma x alpha
    bpdn_tables = [t for t in accuracy_tables(df) if t.name == "accuracy_err_x_bpdn"]
    assert {t.context["algorithm"] for t in bpdn_tables} == {"gelma", "fista"}
    assert list(bpdn_tables[0].data.index.names) == ["sigma", "alpha"]
    [md] = write_reports(summary.folder.path, formats=("md",), figures=False)
    report = md.read_text()
    assert "### Final error to x_bpdn(σ) (err_x_bpdn)" in report
    assert re.search(r"^\|\s+σ\s+\|\s+α\s+\|\s+β=0\.05 median", report, re.M)


def test_a_bpdn_method_runs_once_per_sigma_and_shared_runs_carry_a_curve_per_sigma(run, cache):
    """spgl1_bpdn is given sigma * beta ||b|| and judged against x_bpdn at it (one run per
    sigma); GeLMA's one run serves both sigmas, each cell with its own err_x_bpdn curve,
    first-reached iterations and closest approach, checked here against the truths."""
    import numpy as np

    import benchharness as bh
    from benchharness import load, load_history
    from benchharness.schema import EPSILONS, iters_bpdn_col, iters_own_col

    summary = run("""
    seeds = 1
    beta = [0.0, 0.05]
    sigma = [0.5, 1.0]
    [[instances]]
    family = "gaussian"
    m = 30
    n = 90
    k = 3
    [algorithms.gelma]
    alpha = 2
    max_iter = 400
    tol = 0
    [algorithms.spgl1_bpdn]
    alpha = 1
    max_iter = 20000
    bp_tol = 1e-12
    opt_tol = 1e-12
    ls_tol = 1e-12
    dec_tol = 1e-12
    """)
    df = load(summary.folder.path)
    hist = load_history(summary.folder.path)
    p = bh.instances.make("gaussian", seed=0, m=30, n=90, k=3, beta=0.05)
    unit = 0.05 * np.linalg.norm(p.b)
    truths = {s: bh.truth.bpdn(p, s * unit, cache=False).x for s in (0.5, 1.0)}

    spg = df[df["algorithm"] == "spgl1_bpdn"]
    clean, noisy = spg[spg["beta"] == 0].iloc[0], spg[spg["beta"] > 0]
    # noise-free: sigma = 0 is basis pursuit, judged against x_bp
    assert clean["own_truth"] == "x_bp" and clean["err_own"] < 1e-8
    assert len(noisy) == 2 and (noisy["own_truth"] == "x_bpdn").all()
    assert (noisy["truth_status"] == "certified").all() and noisy["claim_held"].all()
    assert (noisy["err_own"] == noisy["err_x_bpdn"]).all() and (noisy["err_own"] < 1e-5).all()
    for _, cell in noisy.iterrows():
        x = np.load(summary.folder.cells_dir / f"{cell['cell_id']}.x.npy")
        # its own sigma's problem: on that constraint's boundary, at that truth
        assert np.linalg.norm(p.y - p.A @ x) == pytest.approx(cell["sigma"] * unit, rel=1e-6)
        ref = truths[cell["sigma"]]
        assert np.linalg.norm(x - ref) / np.linalg.norm(ref) < 1e-5
        for e in EPSILONS[:3]:
            assert cell[iters_bpdn_col(e)] == cell[iters_own_col(e)] <= cell["iterations"]
    assert noisy["products"].nunique() == 2  # two runs, one per sigma

    gelma = df[(df["algorithm"] == "gelma") & (df["beta"] > 0)]
    assert len(gelma) == 2 and gelma["products"].nunique() == 1  # one run for both sigmas
    assert gelma["err_x_bpdn"].nunique() == 2
    for _, cell in gelma.iterrows():
        h = hist[hist["cell_id"] == cell["cell_id"]].sort_values("iteration")
        assert len(h) == 400 and h["err_x_bpdn"].notna().all()  # every iteration
        x = np.load(summary.folder.cells_dir / f"{cell['cell_id']}.x.npy")
        ref = truths[cell["sigma"]]
        final = np.linalg.norm(x - ref) / np.linalg.norm(ref)
        assert h["err_x_bpdn"].iloc[-1] == pytest.approx(final, rel=1e-9)
        assert cell["err_x_bpdn"] == pytest.approx(final, rel=1e-9)
        best = int(h["err_x_bpdn"].to_numpy().argmin())
        assert cell["min_err_x_bpdn"] == h["err_x_bpdn"].iloc[best]
        assert cell["iter_min_err_x_bpdn"] == h["iteration"].iloc[best]
        for e in EPSILONS:  # the first row within eps, or NaN
            within = h.loc[h["err_x_bpdn"] <= e, "iteration"]
            expected = float(within.iloc[0]) if len(within) else np.nan
            assert cell[iters_bpdn_col(e)] == pytest.approx(expected, nan_ok=True)
    a, b = (hist[hist["cell_id"] == c]["err_x_bpdn"].to_numpy() for c in gelma["cell_id"])
    assert not np.allclose(a, b)  # each sigma its own curve
    # the report: the closest approach per (sigma, alpha), beside the final error
    from benchharness.tables import accuracy_tables

    [closest] = [t for t in accuracy_tables(df) if t.name == "closest_x_bpdn"
                 and t.context["algorithm"] == "gelma"]
    for _, cell in gelma.iterrows():
        at = closest.data.loc[(cell["sigma"], 2.0)]
        assert at[(0.05, "closest")] == cell["min_err_x_bpdn"]
        assert at[(0.05, "at iteration")] == cell["iter_min_err_x_bpdn"]
        assert at[(0.05, "final")] == cell["err_x_bpdn"]
