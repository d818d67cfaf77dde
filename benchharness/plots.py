"""Figures of a run: convergence curves, recovered images, performance profiles, error vs α.

matplotlib is a dependency (figures are part of every report), imported only inside the
functions that draw, so that importing the package stays light; an environment without it
gets the tables and a note saying how to install it. Figures are built on matplotlib's
object API with the Agg canvas (``Figure`` + ``FigureCanvasAgg``), never through
``pyplot``: drawing a report does not switch the backend of, or leave figures open in,
the caller's process (a notebook, a CI job).
"""

from __future__ import annotations

import functools
import io
import json
import math
import os
import re
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .errors import BenchharnessError
from .files import atomic_write_bytes
from .profiles import PROFILE_EPSILONS, Profiles, performance_profiles, spread
from .schema import eps_label
from .store import read_solution

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.image import AxesImage

__all__ = [
    "PLOTS_HINT",
    "SavedFigure",
    "available",
    "convergence_figure",
    "image_figure",
    "performance_profile_figure",
    "error_vs_alpha_figure",
    "new_figure",
    "save_png",
    "write_figures",
    "rebuild_x_true",
]

PLOTS_HINT = "pip install matplotlib"

#: Line styles of successive α, as in the paper's Fig. 3 (solid, dashed, dot-dashed, dotted).
LINESTYLES = ("-", "--", "-.", ":")
#: At most this many α (rows) and β (columns) of recovered images in one figure.
MAX_IMAGE_AXES = 6
#: The side of one recovered image, inches.
IMAGE_PANEL = 2.4
DPI = 90

#: History / result error columns and how the figures name them.
REFERENCES = {"err_x_true": "error to x_true", "err_own": "error to own truth"}


@dataclass(frozen=True)
class SavedFigure:
    """A figure written as PNG: its file name, its caption and where it is."""

    name: str
    title: str
    path: Path


def available() -> bool:
    """True when matplotlib can be imported."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def new_figure(width: float, height: float) -> Figure:
    """A ``width`` x ``height`` inch figure on its own Agg canvas (no pyplot state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _margins(fig: Figure, *, left: float = 0.75, right: float = 0.15, bottom: float = 0.55,
             top: float = 0.5, wspace: float = 0.35, hspace: float = 0.55) -> None:
    """Fixed margins in inches (a layout engine would double the drawing time)."""
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h,
                        wspace=wspace, hspace=hspace)


def save_png(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` as a PNG file (atomically)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    atomic_write_bytes(Path(path), buf.getvalue())
    return Path(path)


def _sorted(values: Any) -> list[float]:
    return sorted({float(v) for v in values})


def _algorithms(df: pd.DataFrame) -> list[str]:
    return sorted({str(a) for a in df["algorithm"]})


def _first_seed_cells(df: pd.DataFrame) -> pd.DataFrame:
    """For each (algorithm, beta, alpha) the cell with the smallest seed."""
    d = df.assign(algorithm=df["algorithm"].astype(str))
    d = d.sort_values(["algorithm", "beta", "alpha", "seed", "cell_id"], kind="stable")
    return d.drop_duplicates(["algorithm", "beta", "alpha"], keep="first")


def _positive(v: np.ndarray) -> np.ndarray:
    """Values for a log axis: non-positive and non-finite entries are not drawn."""
    v = np.asarray(v, dtype=float)
    return np.where(np.isfinite(v) & (v > 0), v, np.nan)


# -- convergence ---------------------------------------------------------------------------
def convergence_figure(results: pd.DataFrame, history: pd.DataFrame, *, instance: str,
                       beta: float) -> Figure | None:
    """Error vs iteration, one line per α (log scale), one column per algorithm.

    The paper's Fig. 3 layout: line styles solid, dashed, dot-dashed, dotted for
    successive α. Top row: error to x_true; bottom row: error to the own truth. Each
    line is the cell with the smallest seed. None when there is no history to draw.
    """
    sel = results[(results["instance"].astype(str) == instance) & (results["beta"] == beta)]
    cells = _first_seed_cells(sel)
    ids = history["cell_id"].astype(str)
    hist = history[ids.isin(set(cells["cell_id"].astype(str)))]
    refs = [c for c in REFERENCES if c in hist.columns and hist[c].notna().any()]
    if cells.empty or hist.empty or not refs:
        return None
    by_cell = {str(cid): h for cid, h in hist.groupby(ids[hist.index], sort=False)}
    algorithms = _algorithms(cells)
    fig = new_figure(4.2 * len(algorithms), 3.0 * len(refs) + 0.3)
    axes = fig.subplots(len(refs), len(algorithms), squeeze=False)
    _margins(fig, left=0.85, top=0.65)
    seed = int(cells["seed"].min())
    for j, alg in enumerate(algorithms):
        rows = cells[cells["algorithm"] == alg].sort_values("alpha")
        for i, ref in enumerate(refs):
            ax: Axes = axes[i, j]
            for k, (_, cell) in enumerate(rows.iterrows()):
                h = by_cell.get(str(cell["cell_id"]))
                if h is None:
                    continue
                ax.plot(h["iteration"], _positive(h[ref].to_numpy()),
                        linestyle=LINESTYLES[k % len(LINESTYLES)],
                        label=f"α={cell['alpha']:g}")
            ax.set_yscale("log")
            ax.set_xlabel("iteration")
            ax.set_ylabel(REFERENCES[ref])
            ax.set_title(f"{alg}, β={beta:g} (seed {seed})", fontsize=9)
            ax.grid(True, which="major", alpha=0.3)
            if ax.lines:
                ax.legend(fontsize=7)
    fig.suptitle(f"Convergence: {instance}", fontsize=10)
    return fig


# -- recovered images ----------------------------------------------------------------------
def _grid(row: Mapping[str, Any]) -> int | None:
    try:
        grid = json.loads(str(row["params"])).get("grid")
    except (ValueError, AttributeError):
        grid = None
    if isinstance(grid, int) and grid * grid == int(row["n"]):
        return grid
    side = math.isqrt(int(row["n"]))
    return side if side * side == int(row["n"]) else None


@functools.lru_cache(maxsize=16)
def _rebuilt_x_true(family: str, params: str, seed: int) -> np.ndarray | None:
    from . import instances

    try:
        kwargs = json.loads(params)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            problem = instances.make(family, seed=seed, beta=0.0, **kwargs)
    except (BenchharnessError, TypeError, ValueError):
        return None
    return None if problem.x_true is None else np.asarray(problem.x_true)


def rebuild_x_true(row: Mapping[str, Any]) -> np.ndarray | None:
    """x_true of a cell's instance, rebuilt from its family, params and seed (None if it
    cannot be). Costs building the instance; stored x_true files are read first."""
    return _rebuilt_x_true(str(row["family"]), str(row["params"]), int(row["seed"]))


def image_figure(results: pd.DataFrame, run_dir: str | os.PathLike[str], *, instance: str,
                 algorithm: str,
                 true_x: Callable[[Mapping[str, Any]], np.ndarray | None] | None = None,
                 ) -> Figure | None:
    """Recovered images |x| (rows α, columns β) under the true image, like Figs. 1 and 4.

    The cells with the smallest seed; x is read from ``cells/<cell_id>.x.npy``
    (:func:`benchharness.store.write_solution`), x_true from ``<cell_id>.x_true.npy``,
    else from ``true_x(row)`` (default :func:`rebuild_x_true`). None when no cell of this
    instance and algorithm stored its x, or x is not a square image.
    """
    sel = results[(results["instance"].astype(str) == instance)
                  & (results["algorithm"].astype(str) == algorithm)]
    if sel.empty:
        return None
    cells = _first_seed_cells(sel)
    first = cells.iloc[0].to_dict()
    grid = _grid(first)
    if grid is None:
        return None
    xs = {str(c): read_solution(run_dir, str(c)) for c in cells["cell_id"]}
    if all(x is None for x in xs.values()):
        return None
    alphas = spread(_sorted(cells["alpha"]), MAX_IMAGE_AXES)
    betas = spread(_sorted(cells["beta"]), MAX_IMAGE_AXES)
    x_true = read_solution(run_dir, str(first["cell_id"]), which="x_true")
    if x_true is None:
        x_true = (true_x or rebuild_x_true)(first)
    vmax = float(np.max(np.abs(x_true))) if x_true is not None else None
    fig, axes, width = _image_grid(rows=len(alphas) + 1, cols=len(betas))
    style = dict(origin="lower", cmap="magma", vmin=0.0, vmax=vmax, interpolation="nearest")
    shown = _draw_true_image(axes[0], x_true, grid, style)
    by_key = {(float(r["alpha"]), float(r["beta"])): str(r["cell_id"]) for _, r in
              cells.iterrows()}
    for i, alpha in enumerate(alphas, start=1):
        for j, beta in enumerate(betas):
            cid = by_key.get((float(alpha), float(beta)))
            x = xs.get(cid) if cid is not None else None
            drawn = _draw_image(axes[i, j], x, grid, style, f"α={alpha:g}, β={beta:g}")
            shown = drawn if drawn is not None else shown
    if shown is not None:
        cax = fig.add_axes(((width - _IMAGE_BAR + 0.2) / width, 0.25, 0.15 / width, 0.5))
        fig.colorbar(shown, cax=cax, label="|x|")
    seed = int(cells["seed"].min())
    fig.suptitle(f"{instance} · {algorithm}\n|x| (seed {seed}; vertical: range, "
                 "horizontal: cross-range)", fontsize=8)
    return fig


#: Inches between image panels, above each for its title, and right of them for the
#: colour bar.
_IMAGE_GAP, _IMAGE_TITLE, _IMAGE_BAR = 0.12, 0.3, 1.0


def _image_grid(rows: int, cols: int) -> tuple[Figure, np.ndarray, float]:
    """A figure of ``rows x cols`` bare square panels and its width in inches."""
    # square panels of IMAGE_PANEL inches packed from the left; the colour bar in its own
    # strip on the right (no margin left empty, images as large as the page allows)
    gap, title, bar = _IMAGE_GAP, _IMAGE_TITLE, _IMAGE_BAR
    width = 0.15 + cols * IMAGE_PANEL + (cols - 1) * gap + bar
    height = 0.75 + rows * (IMAGE_PANEL + title) + 0.1
    fig = new_figure(width, height)
    axes = fig.subplots(rows, cols, squeeze=False)
    fig.subplots_adjust(left=0.15 / width, right=(width - bar) / width, bottom=0.1 / height,
                        top=1 - 0.75 / height, wspace=gap / IMAGE_PANEL,
                        hspace=title / IMAGE_PANEL)
    for ax in axes.ravel():
        ax.set_xticks([])
        ax.set_yticks([])
    return fig, axes, width


def _draw_true_image(top_row: np.ndarray, x_true: np.ndarray | None, grid: int,
                     style: dict[str, Any]) -> AxesImage | None:
    """|x_true| in the first panel of the top row, the rest of the row left blank."""
    top = top_row[0]
    shown = None
    if x_true is not None and x_true.shape == (grid * grid,):
        shown = top.imshow(np.abs(x_true).reshape(grid, grid), **style)
        top.set_title("x_true", fontsize=8)
    else:
        top.text(0.5, 0.5, "x_true unavailable", ha="center", va="center", fontsize=7)
    for ax in top_row[1:]:
        ax.set_axis_off()
    return shown


def _draw_image(ax: Axes, x: np.ndarray | None, grid: int, style: dict[str, Any],
                title: str) -> AxesImage | None:
    """|x| as a grid x grid image in ``ax`` (a note when x was not stored)."""
    ax.set_title(title, fontsize=8)
    if x is None or x.shape != (grid * grid,):
        ax.text(0.5, 0.5, "x not stored", ha="center", va="center", fontsize=7)
        return None
    return ax.imshow(np.abs(x).reshape(grid, grid), **style)


# -- performance profiles ------------------------------------------------------------------
def performance_profile_figure(results: pd.DataFrame,
                               epsilons: Sequence[float] = PROFILE_EPSILONS, *,
                               profiles: Profiles | None = None) -> Figure | None:
    """Dolan–Moré profiles of the cost to reach ε of the own truth, one panel per ε.

    ρ_s(r) is the share of problems on which solver s needed at most r times the
    iterations of the best solver (:func:`benchharness.profiles.performance_profiles`). A
    solver is an algorithm when the algorithms ran a common α, else an (algorithm, α)
    pair (:func:`benchharness.profiles.profile_definition`): then each algorithm has one
    colour and its α (at most three) the line styles solid, dashed, dot-dashed from the
    smallest up. One legend, right of the panels. ``profiles`` (precomputed by
    :func:`~benchharness.profiles.performance_profiles`) replaces ``results`` and
    ``epsilons`` when given. None when there is no profile
    (``profiles.skipped`` says why): fewer than two algorithms, or no problem every
    solver ran.
    """
    profiles = profiles or performance_profiles(results, epsilons)
    panels = [(eps, r) for eps, r in profiles.ratios.items() if len(r) and r.shape[1] >= 2]
    if profiles.skipped or not panels:
        return None
    styles = _profile_styles(profiles)
    width = 4.0 * len(panels)
    legend = 1.7 if profiles.by == "algorithm_alpha" else 1.1
    fig = new_figure(width + legend, 3.4)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    _margins(fig, left=0.7, top=0.6, right=legend)
    for ax, (eps, ratios) in zip(axes, panels, strict=True):
        finite = ratios.to_numpy()[np.isfinite(ratios.to_numpy())]
        top = max(2.0, 2.0 * float(finite.max())) if finite.size else 2.0
        for solver in ratios.columns:
            r = np.sort(ratios[solver].to_numpy())
            taus = np.concatenate([[1.0], r[np.isfinite(r)], [top]])
            rho = [float(np.mean(r <= t)) for t in taus]
            ax.step(taus, rho, where="post", label=str(solver), **styles[str(solver)])
        ax.set_xscale("log", base=2)
        ax.set_xlim(1.0, top)
        ax.set_ylim(-0.02, 1.02)
        # r, not the regularization τ
        ax.set_xlabel(f"ratio r = {profiles.cost} / fewest {profiles.cost}")
        ax.set_ylabel("share of problems")
        ax.set_title(f"ε = {eps_label(eps)} ({len(ratios)} problems)", fontsize=9)
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="center right", frameon=False,
               title="solver", title_fontsize=8)
    fig.suptitle(profiles.title, fontsize=10)
    return fig


def _profile_styles(profiles: Profiles) -> dict[str, dict[str, Any]]:
    """Line colour and style per solver: per algorithm a colour, per α a line style."""
    if profiles.by == "algorithm":
        return {s: {"color": f"C{k % 10}", "linestyle": LINESTYLES[k % len(LINESTYLES)]}
                for k, s in enumerate(profiles.solvers)}
    algorithms = sorted({a for a, _ in profiles.solver_keys()})
    out: dict[str, dict[str, Any]] = {}
    rank: dict[str, int] = {}
    for label, (alg, _) in zip(profiles.solvers, profiles.solver_keys(), strict=True):
        k = rank[alg] = rank.get(alg, -1) + 1
        out[label] = {"color": f"C{algorithms.index(alg) % 10}",
                      "linestyle": LINESTYLES[k % len(LINESTYLES)]}
    return out


# -- error vs alpha ------------------------------------------------------------------------
def same_curve(a: np.ndarray, b: np.ndarray, rtol: float = 1e-2) -> bool:
    """Two curves a reader could not tell apart on a log axis (NaN where both are NaN)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    both = np.isnan(a) & np.isnan(b)
    if not np.array_equal(np.isnan(a), np.isnan(b)) or both.all():
        return bool(both.all())
    return bool(np.allclose(a[~both], b[~both], rtol=rtol, atol=0.0))


def _alpha_ticks(ax: Axes, alphas: Sequence[float]) -> None:
    """Ticks at the α the case ran, labelled plainly; no minor labels to overlap."""
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    shown = [float(a) for a in spread(list(alphas), 8)]
    ax.xaxis.set_major_locator(FixedLocator(shown))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xticklabels([f"{a:g}" for a in shown])


def error_vs_alpha_figure(results: pd.DataFrame, *, instance: str) -> Figure | None:
    """Median final error vs α (log-log), one line per β, one panel per algorithm.

    Solid: error to x_true; dashed: error to the own truth. None when nothing to draw.
    """
    sel = results[results["instance"].astype(str) == instance]
    if sel.empty or sel[list(REFERENCES)].isna().all().all():
        return None
    algorithms = _algorithms(sel)
    fig = new_figure(4.0 * len(algorithms), 3.4)
    axes = fig.subplots(1, len(algorithms), squeeze=False)[0]
    _margins(fig, left=0.85, top=0.6, wspace=0.4)
    betas = _sorted(sel["beta"])
    colors = [f"C{k % 10}" for k in range(len(betas))]
    for ax, alg in zip(axes, algorithms, strict=True):
        g = sel[sel["algorithm"].astype(str) == alg]
        med = g.groupby(["beta", "alpha"], observed=True)[list(REFERENCES)].median()
        for beta, color in zip(betas, colors, strict=True):
            if beta not in med.index.get_level_values(0):
                continue
            m = med.loc[beta]
            true, own = m["err_x_true"].to_numpy(), m["err_own"].to_numpy()
            same = same_curve(true, own)
            ax.plot(m.index, _positive(true), "o-", color=color,
                    label=f"β={beta:g}" + (" (dashed = solid)" if same else ""))
            if not same:  # a dashed line on the solid one would only hide
                ax.plot(m.index, _positive(own), "x--", color=color)
        ax.set_xscale("log")
        ax.set_yscale("log")
        _alpha_ticks(ax, _sorted(g["alpha"]))
        ax.set_xlabel("α (τ = α ||A* y||∞)")
        ax.set_ylabel("median final error")
        ax.set_title(f"{alg} (solid: x_true, dashed: own truth)", fontsize=9)
        ax.grid(True, alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7)
    fig.suptitle(f"Error vs α: {instance}", fontsize=10)
    return fig


# -- all of a run's figures ----------------------------------------------------------------
def _file_name(*parts: object) -> str:
    return re.sub(r"[^A-Za-z0-9._=-]+", "_", "_".join(str(p) for p in parts)).strip("_") + ".png"


def write_figures(results: pd.DataFrame, history: pd.DataFrame,
                  run_dir: str | os.PathLike[str], out_dir: str | os.PathLike[str], *,
                  cost: str = "iterations") -> list[SavedFigure]:
    """Draw every figure of a run into ``out_dir`` (PNG); figures with nothing to show are
    skipped. Raises ImportError without matplotlib."""
    import matplotlib  # noqa: F401  (fail early, before any work)

    out = Path(out_dir)
    saved: list[SavedFigure] = []

    def keep(fig: Figure | None, name: str, title: str) -> None:
        if fig is None:
            return
        try:
            saved.append(SavedFigure(name, title, save_png(fig, out / name)))
        except ValueError as exc:  # e.g. a log axis with no positive value: nothing to show
            warnings.warn(f"figure {name} skipped: {exc}", stacklevel=2)

    instances = sorted({str(v) for v in results["instance"]})
    for inst in instances:
        sel = results[results["instance"].astype(str) == inst]
        for beta in _sorted(sel["beta"]):
            keep(convergence_figure(results, history, instance=inst, beta=beta),
                 _file_name("convergence", inst, f"beta{beta:g}"),
                 f"Convergence, {inst}, β={beta:g}")
        keep(error_vs_alpha_figure(results, instance=inst),
             _file_name("error_vs_alpha", inst), f"Final error vs α, {inst}")
        if (sel["family"].astype(str) == "array_imaging").any():
            for alg in _algorithms(sel):
                keep(image_figure(results, run_dir, instance=inst, algorithm=alg),
                     _file_name("images", inst, alg), f"Recovered images, {inst}, {alg}")
    profiles = performance_profiles(results, cost=cost)
    keep(performance_profile_figure(results, profiles=profiles), "performance_profiles.png",
         profiles.title)
    return saved
