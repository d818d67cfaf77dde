"""reproduce.moscoso2012 reads its run folder: figures and claims from stored rows,
histories and iterates of a hand-made run, no solver called; a stale run is one line."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import benchharness as bh
from benchharness.errors import StaleRun
from benchharness.store import RunFolder, write_solution

pytest.importorskip("matplotlib")

from benchharness.reproduce import moscoso2012 as m  # noqa: E402
from benchharness.reproduce.moscoso2012 import figures  # noqa: E402

CASE = Path(__file__).parents[2] / "cases" / "moscoso2012.toml"
GRID = 3  # 3 x 3 images: what is drawn does not matter here, only where it comes from
X_TRUE = np.array([0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1.5])


def _history(n, e_bp, e_lasso=math.nan):
    k = np.arange(1, n + 1)
    return pd.DataFrame({"iteration": k, "err_x_true": e_bp, "err_x_bp": e_bp,
                         "err_x_lasso": e_lasso, "err_own": e_bp, "residual": 0.1,
                         "objective": 1.0, "support_size": np.full(n, 3)})


def _cells():
    """(algorithm, preset, beta, seed, alpha, max_iter, history) of the cells the figures
    and claims read: Figs. 1-2, Fig. 3 (GeLMA's alphas at 3000 and FISTA), Fig. 4."""
    out = [("gelma", p, 0.0, 0, 20.0, 300, None) for p in m.PRESETS]
    out += [("gelma_3000", "fig1_four", 0.0, 0, a, 3000, _history(40, 10.0 ** -(a / 2)))
            for a in m.FIG3_ALPHAS]
    out.append(("fista", "fig1_four", 0.0, 0, m.FISTA_ALPHA, 3000, _history(40, 0.05, 1e-9)))
    out += [("gelma", "fig1_four", b, s, a, 300, None)
            for b in m.FIG4_BETAS for a in m.FIG4_ALPHAS for s in (0, 1)]
    return out


@pytest.fixture
def stored_run(tmp_path, make_row):
    """A complete moscoso2012 run folder written by hand; ``write(drop=...)`` leaves out
    the cells whose algorithm is ``drop``, ``iterates=False`` stores no final iterate."""

    def write(drop=None, iterates=True):
        folder = RunFolder(tmp_path / "moscoso2012-run")
        folder.write_manifest({"status": "running", "case": "moscoso2012",
                               "case_text": CASE.read_text(), "case_dir": str(CASE.parent)})
        for i, (alg, preset, beta, seed, alpha, budget, hist) in enumerate(_cells()):
            if alg == drop:
                continue
            noisy = beta > 0 and alpha == 2.0
            row = make_row(
                cell_id=f"c{i:03d}", case="moscoso2012", family="array_imaging",
                instance=f"array_imaging[preset={preset}]", n=GRID * GRID,
                params=json.dumps({"preset": preset, "h": 1.0, "normalize": False}),
                algorithm=alg, own_truth="x_lasso" if alg == "fista" else "x_bp",
                alpha=alpha, beta=beta, seed=seed, max_iter=budget,
                lasso_status="certified" if alg == "fista" else "not_computed",
                found=3 - noisy, missed=int(noisy), ghosts=int(noisy), true_support=3,
                exact_support=not noisy, support_threshold=0.1)
            if iterates:
                write_solution(folder, row["cell_id"], X_TRUE * (1 - 1e-4), x_true=X_TRUE)
            folder.write_cell(row, hist if hist is not None else _history(3, 1e-5))
        folder.finalize()
        folder.write_manifest({**folder.read_manifest(), "status": "complete"})
        return folder.path

    return write


@pytest.fixture
def no_solver(monkeypatch):
    """Any solve, truth or instance build fails the test: the reproduction only reads."""

    def refuse(*args, **kwargs):
        raise AssertionError("the reproduction called a solver or built an instance")

    for owner, name in ((bh, "solve"), (bh.truth, "basis_pursuit"), (bh.truth, "lasso"),
                        (bh.instances, "make")):
        monkeypatch.setattr(owner, name, refuse)


def test_figures_and_claims_come_from_the_run_folder(stored_run, no_solver):
    run_dir = stored_run()
    paths = m.write(run_dir)
    assert sorted(p.name for p in paths) == [
        "moscoso2012.md", "moscoso2012_fig1.png", "moscoso2012_fig2.png",
        "moscoso2012_fig3.png", "moscoso2012_fig4.png"]
    md = (run_dir / m.TABLE_FILE).read_text()
    claims = {line.split(" | ")[0].lstrip("| "): line for line in md.splitlines()
              if line.startswith("| ") and " | " in line}
    # Figs. 1-2: the rows' support counts (0 missed, 0 ghosts) at the case's threshold
    assert claims["1a"].endswith("| holds |") and "3/3 found, 0 ghosts" in claims["1a"]
    # Fig. 3: GeLMA alpha 2, 5, 10, 20 at 1e-1, 1e-2.5, 1e-5, 1e-10 from the first iteration
    assert claims["3b"].endswith("| does not hold |")  # alpha = 2 ends at 1e-1 > 1e-6
    # 3d: ||x_lasso - x_bp|| / ||x_bp|| >= (e_b - e_l) / (1 + e_l) from FISTA's history
    assert f">= {(0.05 - 1e-9) / (1 + 1e-9):.2e}" in claims["3d"]
    assert claims["3d"].endswith("| holds |")
    # Fig. 4: alpha = 2 misses a scatterer and shows a ghost at every noise level
    assert "100%" in claims["4b"] and claims["4b"].endswith("| holds |")
    assert claims["4a"].endswith("| does not hold |")
    assert "recomputed" not in md


def test_a_run_without_the_fista_cell_is_stale(stored_run, no_solver):
    run_dir = stored_run(drop="fista")
    with pytest.raises(StaleRun, match="no FISTA alpha = 0.01 cell .* make a fresh run"):
        m.write(run_dir)


def test_a_run_without_stored_iterates_is_one_error_line(stored_run, no_solver, capsys):
    run_dir = stored_run(iterates=False)
    assert m.main([str(run_dir)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ")
    assert "has no stored final iterate" in err and "make a fresh run" in err


# -- Fig. 4's drawing: the paper's symbols and a colour bar ----------------------------------
def test_fig4_panels_name_alpha_and_beta_and_share_one_colour_bar(tmp_path):
    rng = np.random.default_rng(0)
    panels = [[(rng.random((41, 41)), figures.fig4_title(a, b, 0, 1)) for b in m.FIG4_BETAS]
              for a in m.FIG4_ALPHAS]
    panels[1][2] = None  # a cell the run does not have: an empty panel, not an error
    fig = figures.fig4_grid(panels, 1.0, "GeLMA, 300 iterations, noise seed 0")
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert titles[0] == "α = 2, β = 0.05\n0 missed, 1 ghosts"
    assert not any("a=" in t or "b=" in t for t in titles)
    bars = [ax for ax in fig.axes if "|ρ|" in ax.get_ylabel()]
    assert len(bars) == 1  # one colour bar for the grid, on the shared scale
    assert bars[0].get_ylim() == (0.0, 1.0)
    figures.save(fig, tmp_path / "fig4.png")
    assert (tmp_path / "fig4.png").stat().st_size > 0


def test_iteration_counts_are_spelled_in_full():
    """A count shares its float column with NaN (not reached): 1256 stays 1256, not the
    1.26e+03 of three significant digits; errors keep the format."""
    from benchharness.reproduce.moscoso2012 import _spelled_table

    table = _spelled_table(pd.DataFrame({"iterations": [1256.0, float("nan")],
                                         "error": [6.1e-3, 0.25]}))
    assert " 1256 |" in table and "not reached" in table and "1.26e+03" not in table
    assert "0.0061" in table and "0.25" in table
