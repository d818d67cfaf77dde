"""Figures: written as PNG with real content; image panels show the stored x."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import benchharness as bh
from benchharness.schema import EPSILONS, iters_own_col
from benchharness.store import RunFolder, write_solution

pytest.importorskip("matplotlib")

from benchharness import plots  # noqa: E402

GRID = 9
INSTANCE = f"array_imaging[grid={GRID}]"


def _history(n: int, rate: float) -> pd.DataFrame:
    k = np.arange(1, n + 1)
    return pd.DataFrame({"iteration": k, "err_x_true": rate**k, "err_x_bp": rate**k,
                         "err_x_lasso": math.nan, "err_own": rate**k, "residual": 0.1 / k,
                         "objective": 1.0 + 1.0 / k, "support_size": np.full(n, 3)})


def _x_true() -> np.ndarray:
    x = np.zeros(GRID * GRID)
    x[[3, 40, 70]] = [1.0, 2.0, 1.5]  # pixels (0, 3), (4, 4), (7, 7)
    return x


def _recovered(alpha: float) -> np.ndarray:
    x = _x_true() * (1 - 0.01 * alpha)
    x[11] = 0.3  # a ghost at pixel (1, 2)
    return x


@pytest.fixture
def imaging_run(tmp_path, make_row):
    run = RunFolder(tmp_path / "img-run")
    run.write_manifest({"status": "running"})
    i = 0
    for algorithm, own in (("gelma", "x_bp"), ("fista", "x_lasso")):
        for alpha in (2.0, 20.0):
            for seed in (0, 1):
                its = {iters_own_col(e): float(10 * (k + 1) * (2 if algorithm == "fista" else 1))
                       for k, e in enumerate(EPSILONS)}
                row = make_row(cell_id=f"c{i}", run="img-run", family="array_imaging",
                               instance=INSTANCE, params=f'{{"grid": {GRID}}}', n=GRID * GRID,
                               algorithm=algorithm, own_truth=own, alpha=alpha, seed=seed,
                               err_own=1e-3 / alpha, err_x_true=2e-3 / alpha, **its)
                if seed == 0:
                    write_solution(run, row["cell_id"], _recovered(alpha), x_true=_x_true())
                run.write_cell(row, _history(30, 0.5 if alpha > 10 else 0.8))
                i += 1
    run.finalize()
    run.write_manifest({"status": "complete"})
    return run


def test_figures_are_nontrivial_pngs(imaging_run, tmp_path):
    from matplotlib.image import imread

    df, hist = bh.load(imaging_run.path), bh.load_history(imaging_run.path)
    saved = plots.write_figures(df, hist, imaging_run.path, tmp_path / "figs")
    names = sorted(f.name for f in saved)
    assert names == sorted([
        f"convergence_array_imaging_grid={GRID}__beta0.png",
        f"error_vs_alpha_array_imaging_grid={GRID}.png",
        f"images_array_imaging_grid={GRID}__fista.png",
        f"images_array_imaging_grid={GRID}__gelma.png",
        "performance_profiles.png",
    ])
    for fig in saved:
        assert fig.path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        pixels = imread(fig.path)
        assert pixels.ndim == 3 and min(pixels.shape[:2]) >= 200, fig.name
        flat = pixels.reshape(-1, pixels.shape[2])
        assert np.ptp(flat[:, :3]) > 0.5, fig.name  # not a blank canvas
        assert len(np.unique(flat[:, :3], axis=0)) > 20, fig.name
        ink = np.mean(flat[:, :3].min(axis=1) < 0.9)
        assert 0.005 < ink < 0.95, (fig.name, ink)


def test_image_panels_show_the_stored_x_as_a_grid_image(imaging_run):
    df = bh.load(imaging_run.path)
    fig = plots.image_figure(df, imaging_run.path, instance=INSTANCE, algorithm="gelma")
    shown = {ax.get_title(): ax.images[0].get_array() for ax in fig.axes if ax.images}
    assert set(shown) == {"x_true", "α=2, β=0", "α=20, β=0"}
    np.testing.assert_array_equal(shown["x_true"], _x_true().reshape(GRID, GRID))
    image = np.asarray(shown["α=20, β=0"])
    np.testing.assert_allclose(image, np.abs(_recovered(20.0)).reshape(GRID, GRID))
    assert image[1, 2] == pytest.approx(0.3)  # row: range index, column: cross-range index


def test_image_panels_rebuild_x_true_when_it_was_not_stored(imaging_run):
    for f in imaging_run.cells_dir.glob("*.x_true.npy"):
        f.unlink()
    df = bh.load(imaging_run.path)
    asked = []

    def true_x(row):
        asked.append((row["family"], row["seed"]))
        return 2 * _x_true()

    fig = plots.image_figure(df, imaging_run.path, instance=INSTANCE, algorithm="fista",
                             true_x=true_x)
    assert asked == [("array_imaging", 0)]
    top = [ax for ax in fig.axes if ax.get_title() == "x_true"][0]
    np.testing.assert_array_equal(top.images[0].get_array(), 2 * _x_true().reshape(GRID, GRID))


def test_no_image_figure_without_stored_solutions(imaging_run):
    for f in imaging_run.cells_dir.glob("*.npy"):
        f.unlink()
    df = bh.load(imaging_run.path)
    assert plots.image_figure(df, imaging_run.path, instance=INSTANCE, algorithm="gelma") is None


def test_convergence_has_one_line_per_alpha_in_the_papers_styles(imaging_run):
    df, hist = bh.load(imaging_run.path), bh.load_history(imaging_run.path)
    fig = plots.convergence_figure(df, hist, instance=INSTANCE, beta=0.0)
    axes = fig.axes
    assert len(axes) == 4  # (x_true, own truth) x (fista, gelma)
    for ax in axes:
        assert ax.get_yscale() == "log"
        assert [line.get_label() for line in ax.lines] == ["α=2", "α=20"]
        assert [line.get_linestyle() for line in ax.lines] == ["-", "--"]
        np.testing.assert_array_equal(ax.lines[0].get_xdata(), np.arange(1, 31))


def test_performance_profile_needs_two_algorithms(imaging_run):
    df = bh.load(imaging_run.path)
    fig = plots.performance_profile_figure(df, epsilons=(1e-4,))
    (ax,) = fig.axes
    curves = {line.get_label(): line for line in ax.lines}
    # gelma is best on every problem (fista needs twice the iterations)
    assert curves["gelma"].get_ydata()[0] == 1.0
    assert curves["fista"].get_ydata()[0] == 0.0 and curves["fista"].get_ydata()[-1] == 1.0
    one = df[df["algorithm"].astype(str) == "gelma"]
    assert plots.performance_profile_figure(one) is None


def test_importing_report_and_plots_does_not_import_matplotlib():
    code = ("import sys, benchharness.plots, benchharness.report, benchharness.commands.report; "
            "sys.exit('matplotlib' in sys.modules)")
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def _disjoint_run(tmp_path, make_row):
    """GeLMA at α 2, 20 and FISTA at α 0.01, 0.1 (no α shared) on seeds 0 and 1."""
    eps = 1e-4
    iters = {("gelma", 2.0): (40.0, math.nan), ("gelma", 20.0): (20.0, 30.0),
             ("fista", 0.01): (80.0, 60.0), ("fista", 0.1): (math.nan, 15.0)}
    run = RunFolder(tmp_path / "disjoint")
    run.write_manifest({"status": "running"})
    for i, ((algorithm, alpha), per_seed) in enumerate(iters.items()):
        for seed, n in enumerate(per_seed):
            run.write_cell(make_row(
                cell_id=f"d{i}{seed}", algorithm=algorithm, alpha=alpha, seed=seed,
                own_truth="x_bp" if algorithm == "gelma" else "x_lasso",
                **{iters_own_col(e): math.nan for e in EPSILONS} | {iters_own_col(eps): n}))
    run.finalize()
    run.write_manifest({"status": "complete"})
    return run


def test_performance_profile_is_drawn_per_algorithm_alpha_for_disjoint_grids(tmp_path,
                                                                             make_row):
    df = bh.load(_disjoint_run(tmp_path, make_row).path)
    fig = plots.performance_profile_figure(df, epsilons=(1e-4,))
    assert fig is not None
    (ax,) = fig.axes
    curves = {line.get_label(): line for line in ax.lines}
    assert list(curves) == ["fista α=0.01", "fista α=0.1", "gelma α=2", "gelma α=20"]
    # ratios: seed 0 over 20 (gelma 20): 4, inf, 2, 1; seed 1 over 15 (fista 0.1): 4, 1, inf, 2
    steps = {label: (list(line.get_xdata()), list(line.get_ydata()))
             for label, line in curves.items()}
    assert steps == {
        "fista α=0.01": ([1.0, 4.0, 4.0, 8.0], [0.0, 1.0, 1.0, 1.0]),
        "fista α=0.1": ([1.0, 1.0, 8.0], [0.5, 0.5, 0.5]),
        "gelma α=2": ([1.0, 2.0, 8.0], [0.0, 0.5, 0.5]),
        "gelma α=20": ([1.0, 1.0, 2.0, 8.0], [0.5, 0.5, 1.0, 1.0]),
    }
    assert ax.get_xlim() == (1.0, 8.0) and ax.get_title() == "ε = 1e-04 (2 problems)"
    # one colour per algorithm, one line style per α (smallest solid)
    color = {k: line.get_color() for k, line in curves.items()}
    assert color["gelma α=2"] == color["gelma α=20"] != color["fista α=0.1"]
    assert color["fista α=0.01"] == color["fista α=0.1"]
    assert [curves[k].get_linestyle() for k in ("gelma α=2", "gelma α=20")] == ["-", "--"]
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == list(curves)
    assert "per (algorithm, α)" in fig.texts[0].get_text()  # the suptitle


def test_disjoint_grids_write_the_profile_png(tmp_path, make_row):
    run = _disjoint_run(tmp_path, make_row)
    df, hist = bh.load(run.path), bh.load_history(run.path)
    saved = plots.write_figures(df, hist, run.path, tmp_path / "figs")
    (profile,) = [f for f in saved if f.name == "performance_profiles.png"]
    assert profile.title == ("Performance profiles per (algorithm, α): iterations to reach ε "
                             "of the own truth")
    assert profile.path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# -- figures a reader can read (issue 15.7) ----------------------------------------------------
def test_error_vs_alpha_ticks_are_the_alphas_and_no_minor_labels_overlap(imaging_run):
    fig = plots.error_vs_alpha_figure(bh.load(imaging_run.path), instance=INSTANCE)
    fig.canvas.draw()
    for ax in fig.axes:
        assert [t.get_text() for t in ax.get_xticklabels()] == ["2", "20"]
        assert not [t for t in ax.get_xticklabels(minor=True) if t.get_text()]


def test_error_vs_alpha_says_same_curve_instead_of_hiding_the_dashed_one(imaging_run):
    df = bh.load(imaging_run.path)
    same = df.assign(err_own=df["err_x_true"])  # noiseless and unique: own truth = x_true
    fig = plots.error_vs_alpha_figure(same, instance=INSTANCE)
    for ax in fig.axes:
        assert len(ax.lines) == 1 and ax.lines[0].get_label() == "β=0 (dashed = solid)"
    apart = plots.error_vs_alpha_figure(df, instance=INSTANCE)  # err_own = err_x_true / 2
    assert all(len(ax.lines) == 2 for ax in apart.axes)
    assert plots.same_curve(np.array([1e-3, np.nan]), np.array([1.001e-3, np.nan]))
    assert not plots.same_curve(np.array([1e-3, 1e-4]), np.array([1e-3, 2e-4]))


def test_image_panels_fill_the_figure_from_the_left(imaging_run):
    fig = plots.image_figure(bh.load(imaging_run.path), imaging_run.path, instance=INSTANCE,
                             algorithm="gelma")
    fig.canvas.draw()
    width, height = fig.get_size_inches()
    images = [ax for ax in fig.axes if ax.images]
    left = min(ax.get_position().x0 for ax in images) * width
    side = min(ax.get_position().width * width for ax in images)
    assert left < 0.3  # inches: no empty margin left of the images
    assert side >= 2.0  # inches per image, not thumbnails
    bar = [ax for ax in fig.axes if ax.get_ylabel() == "|x|"]
    assert len(bar) == 1 and bar[0].get_position().x0 * width > left + side


def test_profile_axis_is_the_ratio_not_the_regularization(imaging_run):
    fig = plots.performance_profile_figure(bh.load(imaging_run.path), epsilons=(1e-4,))
    (ax,) = fig.axes
    assert "τ" not in ax.get_xlabel() and ax.get_xlabel().startswith("ratio r")
