"""The facts of section 3, computed once from the run: what the figures draw and the claims judge.

:func:`gather` reads the cells each figure is about and keeps, per figure, what its
picture shows and what its claims quote (a dataclass each); the figures and the claim
table are drawn from these facts and read the run no further. A figure whose cells the
run lacks has None and a note; a missing FISTA cell is a :class:`StaleRun`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ...errors import StaleRun
from .run import Run, base, err_column, first_below, history_of, iterates, one, rel, value_at
from .settings import (
    FIG1_ALPHA,
    FIG3_ALPHAS,
    FIG4_ALPHAS,
    FIG4_BETAS,
    FISTA_ALPHA,
    FRESH,
    PAPER_BUDGET,
    PRESETS,
)

__all__ = ["Recovery", "Curve", "FistaRun", "Fig3", "Panel", "Fig4", "Facts", "gather",
           "noise_table", "sensitivity", "EPSILONS"]

#: The distances to x_bp at which Fig. 3's curves are read (claim 3a).
EPSILONS = (1e-2, 1e-4, 1e-6)


@dataclass(frozen=True)
class Recovery:
    """One noiseless configuration at alpha = 20, 300 iterations (Figs. 1-2)."""

    x: np.ndarray
    x_true: np.ndarray
    found: int
    missed: int
    ghosts: int

    @property
    def k(self) -> int:
        return int(np.sum(self.x_true != 0))

    @property
    def err(self) -> float:
        return rel(self.x, self.x_true)

    @property
    def max_abs(self) -> float:
        """``max |x - x_true| / max |x_true|``: Fig. 2's 'no apparent difference'."""
        return float(np.max(np.abs(self.x - self.x_true)) / np.max(np.abs(self.x_true)))


@dataclass(frozen=True)
class Curve:
    """GeLMA at one alpha on the noiseless four-scatterer problem (Fig. 3, left)."""

    history: pd.DataFrame
    column: str  # err_x_bp, or err_x_true where the run has no x_bp
    reached: dict[float, float]  # eps -> first iteration at or below it (NaN: never)
    at_paper_budget: float
    final: float


@dataclass(frozen=True)
class FistaRun:
    """FISTA alpha = 0.01 on the same problem (Fig. 3, right).

    ``lasso_to_bp`` bounds how far its exact LASSO solution is from x_bp from the run's
    own numbers: with ``e_b`` and ``e_l`` the final iterate's relative distances to x_bp
    and to x_lasso, ``||x_lasso - x_bp|| / ||x_bp|| >= (e_b - e_l) / (1 + e_l)`` (the
    triangle inequality, with ``||x_lasso|| <= ||x_bp|| + ||x_lasso - x_bp||``).
    """

    history: pd.DataFrame
    lasso_status: str
    bp_status: str
    lasso_to_bp: float
    at_paper_budget: float
    final_bp: float
    final_lasso: float
    lasso_reached_1e6: float
    at_gelma20_1e6: float  # its distance to x_bp where GeLMA alpha = 20 reaches 1e-6


@dataclass(frozen=True)
class Fig3:
    budget: int
    gelma: dict[float, Curve]
    fista: FistaRun


@dataclass(frozen=True)
class Panel:
    """One image of Fig. 4: GeLMA at (alpha, beta), 300 iterations, one noise seed."""

    alpha: float
    beta: float
    image: np.ndarray  # |x| on the imaging grid
    missed: int
    ghosts: int


@dataclass(frozen=True)
class Fig4:
    seed: int
    vmax: float  # the largest true reflectivity: the panels' shared scale
    panels: list[list[Panel | None]]  # rows alpha, columns beta; None: no such cell


@dataclass
class Facts:
    """Everything the figures and the claims need, per figure (None: the run lacks it)."""

    recovery: dict[str, Recovery] | None
    long_budget: tuple[int, dict[str, pd.Series]] | None  # claim 1c: alpha = 20 at the longest
    fig3: Fig3 | None
    fig4: Fig4 | None
    noisy: pd.DataFrame  # GeLMA on the noisy fig1_four problem, 300 iterations
    noise: pd.DataFrame  # :func:`noise_table`
    sensitivity: pd.DataFrame  # :func:`sensitivity`
    notes: list[str] = field(default_factory=list)


def _recovery(run: Run, notes: list[str]) -> dict[str, Recovery] | None:
    rows = base(run.rows)
    out = {}
    for preset in PRESETS:
        row = one(rows[rows["function"] == "gelma"], preset=preset, beta=0.0,
                  alpha=FIG1_ALPHA, max_iter=PAPER_BUDGET)
        if row is None:
            notes.append(f"Fig. 1: no GeLMA alpha = 20, 300-iteration cell for {preset}")
            return None
        x, x_true = iterates(run, row)
        found, missed, ghosts = (int(row[c]) for c in ("found", "missed", "ghosts"))
        out[preset] = Recovery(x, x_true, found, missed, ghosts)
    return out


def _long_budget(run: Run) -> tuple[int, dict[str, pd.Series]] | None:
    rows = base(run.rows)
    long = rows[(rows["function"] == "gelma") & (rows["beta"] == 0.0)
                & np.isclose(rows["alpha"], FIG1_ALPHA)]
    if long.empty:
        return None
    budget = int(long["max_iter"].max())
    cells = {p: one(long, preset=p, max_iter=budget) for p in PRESETS}
    if any(r is None for r in cells.values()):
        return None
    return budget, {p: r for p, r in cells.items() if r is not None}


def _fista(run: Run, gelma20: Curve) -> FistaRun:
    cells = base(run.rows)
    row = one(cells[cells["function"] == "fista"], preset="fig1_four", beta=0.0,
              alpha=FISTA_ALPHA)
    if row is None:
        raise StaleRun(f"{run.path}: no FISTA alpha = {FISTA_ALPHA:g} cell on the noiseless "
                       f"fig1_four problem: the run predates it in the case; {FRESH}")
    hist = history_of(run, str(row["cell_id"]))
    e_b, e_l = float(hist["err_x_bp"].iloc[-1]), float(hist["err_x_lasso"].iloc[-1])
    it20 = gelma20.reached[1e-6]
    return FistaRun(
        history=hist, lasso_status=str(row["lasso_status"]), bp_status=str(row["bp_status"]),
        lasso_to_bp=(e_b - e_l) / (1.0 + e_l),
        at_paper_budget=value_at(hist, "err_x_bp", PAPER_BUDGET), final_bp=e_b, final_lasso=e_l,
        lasso_reached_1e6=first_below(hist, "err_x_lasso", 1e-6),
        at_gelma20_1e6=value_at(hist, "err_x_bp", int(it20)) if math.isfinite(it20)
        else math.nan)


def _fig3(run: Run, notes: list[str]) -> Fig3 | None:
    rows = base(run.rows)
    gel = rows[(rows["function"] == "gelma") & (rows["preset"] == "fig1_four")
               & (rows["beta"] == 0.0)]
    if gel.empty:
        notes.append("Fig. 3: no noiseless fig1_four GeLMA cell")
        return None
    budget = int(gel["max_iter"].max())
    curves = {}
    for a in FIG3_ALPHAS:
        row = one(gel, alpha=a, max_iter=budget)
        if row is None:
            continue
        hist = history_of(run, str(row["cell_id"]))
        col = err_column(hist)
        curves[a] = Curve(hist, col, {e: first_below(hist, col, e) for e in EPSILONS},
                          value_at(hist, col, PAPER_BUDGET), float(hist[col].iloc[-1]))
    if FIG1_ALPHA not in curves:
        notes.append("Fig. 3: no GeLMA alpha = 20 cell at the longest budget")
        return None
    return Fig3(budget, curves, _fista(run, curves[FIG1_ALPHA]))


def _noisy(run: Run) -> pd.DataFrame:
    rows = base(run.rows)
    return rows[(rows["function"] == "gelma") & (rows["preset"] == "fig1_four")
                & (rows["max_iter"] == PAPER_BUDGET) & (rows["beta"] > 0)]


def _fig4(run: Run, noisy: pd.DataFrame, notes: list[str]) -> Fig4 | None:
    if noisy.empty:
        notes.append("Fig. 4: no noisy GeLMA 300-iteration cell")
        return None
    seed = int(noisy["seed"].min())
    panels: list[list[Panel | None]] = []
    vmax = 0.0
    for a in FIG4_ALPHAS:
        panels.append([])
        for b in FIG4_BETAS:
            row = one(noisy, alpha=a, beta=b, seed=seed)
            if row is None:
                panels[-1].append(None)
                continue
            x, x_true = iterates(run, row)
            grid = int(math.isqrt(x.size))
            vmax = max(vmax, float(np.max(np.abs(x_true))))
            panels[-1].append(Panel(a, b, np.abs(x).reshape(grid, grid), int(row["missed"]),
                                    int(row["ghosts"])))
    return Fig4(seed, vmax, panels)


def noise_table(run: Run) -> pd.DataFrame:
    """Support recovery over noise seeds per (budget, alpha, beta) on fig1_four, GeLMA."""
    rows = base(run.rows)
    rows = rows[(rows["function"] == "gelma") & (rows["preset"] == "fig1_four")
                & (rows["beta"] > 0)]
    if rows.empty:
        return pd.DataFrame()
    d = rows.assign(all_found=rows["missed"] == 0,
                    exact=(rows["missed"] == 0) & (rows["ghosts"] == 0),
                    one_missed=rows["missed"] >= 1)
    g = d.groupby(["max_iter", "alpha", "beta"], observed=True)
    out = pd.DataFrame({
        "seeds": g.size(),
        "found (median)": g["found"].median(),
        "missed (median)": g["missed"].median(),
        "ghosts (median)": g["ghosts"].median(),
        "all 4 found": g["all_found"].mean(),
        "exact support": g["exact"].mean(),
        "err_x_true (median)": g["err_x_true"].median(),
    }).reset_index()
    return out.rename(columns={"max_iter": "iterations"})


def sensitivity(run: Run) -> pd.DataFrame:
    """The noiseless key claims at h = 0.5 and with unit-norm columns, next to the paper's,
    and iterations to 1e-6 at the default step against the whole-matrix rule."""
    noiseless = run.rows[(run.rows["preset"] == "fig1_four") & (run.rows["beta"] == 0.0)]
    whole = noiseless[noiseless["function"] == "gelma[whole_matrix]"]
    rows = noiseless[noiseless["function"] == "gelma"]
    out = []
    for (h, norm), g in rows.groupby(["h", "normalize"]):
        longest = int(g["max_iter"].max())
        r = {"h": h, "normalized columns": bool(norm)}
        row300 = one(g, alpha=FIG1_ALPHA, max_iter=PAPER_BUDGET)
        if row300 is not None:
            r["alpha=20, 300 it.: err_x_true"] = float(row300["err_x_true"])
            r["missed/ghosts"] = f"{int(row300['missed'])}/{int(row300['ghosts'])}"
        for a in FIG3_ALPHAS:
            row = one(g, alpha=a, max_iter=longest)
            if row is not None:
                r[f"alpha={a:g}: it. to 1e-6"] = float(row["iters_own_1e-06"])
            other = one(whole[(whole["h"] == h) & (whole["normalize"] == norm)], alpha=a)
            if other is not None:
                r[f"alpha={a:g}, whole-matrix step"] = float(other["iters_own_1e-06"])
        out.append(r)
    return pd.DataFrame(out)


def gather(run: Run) -> Facts:
    """The facts of every figure and claim, in the order the notes are written."""
    notes: list[str] = []
    recovery = _recovery(run, notes)
    fig3 = _fig3(run, notes)
    noisy = _noisy(run)
    fig4 = _fig4(run, noisy, notes)
    return Facts(recovery=recovery, long_budget=_long_budget(run), fig3=fig3, fig4=fig4,
                 noisy=noisy, noise=noise_table(run), sensitivity=sensitivity(run), notes=notes)
