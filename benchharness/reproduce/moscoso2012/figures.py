"""Figs. 1-4 of section 3, drawn from the facts (:mod:`.facts`): no cell is read here."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .facts import Facts, Fig3, Fig4, Recovery
from .settings import FIG1_ALPHA, FISTA_ALPHA, PAPER_BUDGET

__all__ = ["draw", "fig4_title", "fig4_grid", "save"]


def _figure(width: float, height: float) -> Any:
    from ...plots import new_figure

    return new_figure(width, height)


def save(fig: Any, path: Path) -> Path:
    from ...plots import save_png

    return save_png(fig, path)


def _imshow(ax: Any, img: np.ndarray, vmax: float, title: str) -> Any:
    """One |ρ| panel on the figures' shared scale; the image, for a colour bar."""
    image = ax.imshow(img, cmap="hot", vmin=0.0, vmax=vmax, origin="lower",
                      interpolation="nearest")
    ax.set_title(title, fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])
    return image


def _fig1_and_2(recovery: dict[str, Recovery], out: Path) -> list[Path]:
    """Fig. 1 (true vs recovered images) and Fig. 2 (pixel values) of the noiseless
    configurations."""
    grid = math.isqrt(next(iter(recovery.values())).x_true.size)
    fig = _figure(7.5, 5.0)
    axes = fig.subplots(2, 3)
    fig2 = _figure(9.0, 2.8)
    axes2 = fig2.subplots(1, 3)
    for k, (preset, r) in enumerate(recovery.items()):
        vmax = float(np.max(np.abs(r.x_true)))
        _imshow(axes[0, k], np.abs(r.x_true).reshape(grid, grid), vmax, f"{preset}: true")
        _imshow(axes[1, k], np.abs(r.x).reshape(grid, grid), vmax,
                f"GeLMA a={FIG1_ALPHA:g}, {PAPER_BUDGET} it.")
        ax = axes2[k]
        idx = np.arange(r.x.size)
        ax.plot(idx, np.abs(r.x_true), "o", mfc="none", color="tab:blue", ms=5, label="exact")
        ax.plot(idx, np.abs(r.x), "x", color="tab:green", ms=4, label="GeLMA")
        ax.set_title(preset, fontsize=8)
        ax.set_xlabel("pixel", fontsize=8)
        ax.tick_params(labelsize=7)
    axes2[0].legend(fontsize=7)
    axes2[0].set_ylabel("|rho|", fontsize=8)
    fig.tight_layout()
    fig2.tight_layout()
    return [save(fig, out / "moscoso2012_fig1.png"), save(fig2, out / "moscoso2012_fig2.png")]


def _fig3(f3: Fig3, out: Path) -> Path:
    """Distance to x_bp against the iteration: GeLMA's alphas (left), GeLMA alpha = 20
    against FISTA alpha = 0.01 (right)."""
    styles = ("-", "--", "-.", ":")
    fig = _figure(9.0, 3.4)
    left, right = fig.subplots(1, 2)
    for (a, curve), ls in zip(f3.gelma.items(), styles, strict=False):
        left.semilogy(curve.history["iteration"], curve.history[curve.column].clip(lower=1e-17),
                      ls, color="k", label=f"GeLMA alpha={a:g}")
    g20 = f3.gelma[FIG1_ALPHA]
    right.semilogy(g20.history["iteration"], g20.history[g20.column].clip(lower=1e-17), ":",
                   color="k", label=f"GeLMA alpha={FIG1_ALPHA:g}")
    fista = f3.fista.history
    right.semilogy(fista["iteration"], fista["err_x_bp"].clip(lower=1e-17), "-", color="k",
                   label=f"FISTA alpha={FISTA_ALPHA:g}, to x_bp")
    right.semilogy(fista["iteration"], fista["err_x_lasso"].clip(lower=1e-17), "-",
                   color="tab:red", label="FISTA, to its x_lasso")
    for ax, title in ((left, "GeLMA, fig1_four, noiseless"),
                      (right, f"GeLMA alpha={FIG1_ALPHA:g} vs FISTA alpha={FISTA_ALPHA:g}")):
        ax.set_xlabel("iteration", fontsize=8)
        ax.set_ylabel("||rho - rho_bp|| / ||rho_bp||", fontsize=8)
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    return save(fig, out / "moscoso2012_fig3.png")


def fig4_title(alpha: float, beta: float, missed: int, ghosts: int) -> str:
    return f"α = {alpha:g}, β = {beta:g}\n{missed} missed, {ghosts} ghosts"


def fig4_grid(panels: Sequence[Sequence[tuple[np.ndarray, str] | None]], vmax: float,
              title: str) -> Any:
    """Fig. 4's grid of |ρ| images (None: a panel without its cell), one shared colour bar."""
    rows, cols = len(panels), max(len(r) for r in panels)
    fig = _figure(2.1 * cols + 0.9, 2.2 * rows + 0.5)
    axes = fig.subplots(rows, cols, squeeze=False)
    image = None
    for i, row in enumerate(panels):
        for j in range(cols):
            ax = axes[i, j]
            panel = row[j] if j < len(row) else None
            if panel is None:
                ax.set_axis_off()
                continue
            img, label = panel
            image = _imshow(ax, img, vmax, label)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout(rect=(0.0, 0.0, 0.88, 1.0))
    if image is not None:
        bar = fig.colorbar(image, cax=fig.add_axes((0.9, 0.08, 0.025, 0.82)))
        bar.set_label("|ρ| (recovered reflectivity)", fontsize=8)
        bar.ax.tick_params(labelsize=7)
    return fig


def _fig4(f4: Fig4, out: Path) -> Path:
    panels = [[None if p is None else (p.image, fig4_title(p.alpha, p.beta, p.missed, p.ghosts))
               for p in row] for row in f4.panels]
    fig = fig4_grid(panels, f4.vmax, f"GeLMA, {PAPER_BUDGET} iterations, noise seed {f4.seed}")
    return save(fig, out / "moscoso2012_fig4.png")


def draw(facts: Facts, out: Path) -> list[Path]:
    """Every figure the facts have, into ``out``; the paths written."""
    paths: list[Path] = []
    if facts.recovery is not None:
        paths += _fig1_and_2(facts.recovery, out)
    if facts.fig3 is not None:
        paths.append(_fig3(facts.fig3, out))
    if facts.fig4 is not None:
        paths.append(_fig4(facts.fig4, out))
    return paths
