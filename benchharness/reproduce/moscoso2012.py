"""The seed paper's section 3, figure by figure and claim by claim, from a finished run.

Moscoso, Novikov, Papanicolaou, Ryzhik, "A differential equations approach to
l1-minimization with applications to array imaging" (``reference/000_*.txt``), section 3.
Run ``python -m benchharness run moscoso2012`` (``cases/moscoso2012.toml``), then

    python -m benchharness.reproduce.moscoso2012 RUN_DIR

which writes into ``RUN_DIR/figures/``:

- ``moscoso2012_fig1.png`` — true (top) vs GeLMA (bottom) images of the three noiseless
  configurations, alpha = 20, 300 iterations (the paper's Fig. 1);
- ``moscoso2012_fig2.png`` — pixel values, exact (blue circles) vs recovered (green
  crosses) (Fig. 2);
- ``moscoso2012_fig3.png`` — relative distance to the exact BP solution vs iteration: GeLMA
  alpha = 2, 5, 10, 20 (left), GeLMA alpha = 20 vs FISTA alpha = 0.01 (right) (Fig. 3);
- ``moscoso2012_fig4.png`` — recovered images, rows alpha = 2, 20, 100, 200, columns
  beta = 0.05, 0.1, 0.3, for the smallest noise seed, 300 iterations (Fig. 4);

and ``RUN_DIR/moscoso2012.md``: every claim of section 3 with our number and a verdict,
the support-recovery table over noise seeds at each iteration budget, and the
sensitivity of the noiseless claims to the grid spacing and to column normalization.

Everything is read from the run folder: the rows, the histories and the final iterates
the runner stored (:func:`benchharness.store.write_solution`); no solver runs again. A run
that lacks what a figure or claim needs (made by an older case or version: no FISTA
alpha = 0.01 cell, no stored iterate, a missing column) is refused with one line saying
what is missing (:class:`~benchharness.errors.StaleRun`); a fresh ``run moscoso2012``
has it all.

Verdict rules (stated once, used for every row):

- a scatterer is *found* when its pixel exceeds ``support_threshold`` times the largest
  true reflectivity (the case's, 0.1); a *ghost* is any other pixel above it;
- "exact recovery" of Figs. 1-2 holds when every configuration has its support exactly
  and ``max |x - x_true| <= 1e-2 max x_true`` (1 % of the largest reflectivity: what a
  plot like Fig. 2 can show);
- a Fig. 4 statement about one (alpha, beta) holds when it is true for at least half of
  the noise seeds; the share is always printed.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import pandas as pd

from ..errors import StaleRun

__all__ = ["write", "main", "PAPER", "FIG3_ALPHAS", "FIG4_ALPHAS", "FIG4_BETAS",
           "PAPER_BUDGET", "FISTA_ALPHA", "REFLECTIVITY_TOL"]

PAPER = "Moscoso, Novikov, Papanicolaou, Ryzhik (section 3)"
PRESETS = ("fig1_three", "fig1_six", "fig1_four")
FIG1_ALPHA = 20.0
FIG3_ALPHAS = (2.0, 5.0, 10.0, 20.0)
FISTA_ALPHA = 0.01
FIG4_ALPHAS = (2.0, 20.0, 100.0, 200.0)
FIG4_BETAS = (0.05, 0.1, 0.3)
PAPER_BUDGET = 300
#: Fig. 2's "no apparent difference": max |x - x_true| at most this share of max x_true.
REFLECTIVITY_TOL = 1e-2
#: A Fig. 4 statement holds when it is true for at least this share of the noise seeds.
MAJORITY = 0.5
FIGURES = "figures"
TABLE_FILE = "moscoso2012.md"
#: What a stale run's message ends with.
_FRESH = "make a fresh run: python -m benchharness run moscoso2012"


# -- the run's cells ----------------------------------------------------------------------
@dataclass
class Run:
    """A finished moscoso2012 run folder: rows, history, the case's algorithm tables."""

    path: Path
    rows: pd.DataFrame
    history: pd.DataFrame
    functions: dict[str, tuple[str, dict[str, Any], float]]  # label -> (function, settings, tol)
    support_threshold: float
    notes: list[str] = field(default_factory=list)
    seconds: dict[str, float] = field(default_factory=dict)
    solutions: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


def _case_tables(path: Path) -> tuple[dict[str, tuple[str, dict[str, Any], float]], float]:
    """label -> (function, settings, tol) and the support threshold, from the case text
    the run's manifest keeps."""
    from .. import case as case_mod
    from ..errors import InvalidRun
    from ..store import RunFolder

    manifest = RunFolder(path).read_manifest()
    text = manifest.get("case_text")
    if not isinstance(text, str):
        raise InvalidRun(f"{path}: the manifest holds no case_text")
    parsed = case_mod.parse_case(text, name=str(manifest.get("case", "moscoso2012")),
                                 source=str(path / "manifest.json"),
                                 base_dir=str(manifest.get("case_dir") or path))
    functions = {g.name: (g.function, dict(g.settings), float(g.tol))
                 for g in parsed.algorithms}
    return functions, float(parsed.support_threshold)


def _params(rows: pd.DataFrame) -> pd.DataFrame:
    parsed = [json.loads(str(p)) for p in rows["params"]]
    out = rows.copy()
    out["preset"] = [p.get("preset") for p in parsed]
    out["h"] = [float(p.get("h", 1.0)) for p in parsed]
    out["normalize"] = [bool(p.get("normalize", False)) for p in parsed]
    out["algorithm"] = out["algorithm"].astype(str)
    return out


def open_run(run_dir: str | os.PathLike[str]) -> Run:
    from .. import store

    path = Path(run_dir)
    rows = _params(store.load(path))
    rows = rows[rows["family"].astype(str) == "array_imaging"]
    history = store.load_history(path)
    functions, threshold = _case_tables(path)
    rows = rows.assign(function=[_function_label(*functions.get(a, (a, {}, 0.0))[:2])
                                 for a in rows["algorithm"]])
    return Run(path, rows, history, functions, threshold)


def _function_label(function: str, settings: Mapping[str, Any]) -> str:
    """The function, with the step rule when a table sets one (``gelma[whole_matrix]``):
    the claims read the default step's cells, the sensitivity table also the others."""
    rule = settings.get("step_rule")
    return function if rule in (None, "support") else f"{function}[{rule}]"


def _base(rows: pd.DataFrame) -> pd.DataFrame:
    """Cells of the paper's geometry (h = 1, raw columns)."""
    return rows[(rows["h"] == 1.0) & (~rows["normalize"])]


def _x(run: Run, row: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """(final iterate, x_true) of a cell, as the run stored them."""
    from .. import store

    cell = str(row["cell_id"])
    if cell not in run.solutions:
        x = store.read_solution(run.path, cell)
        x_true = store.read_solution(run.path, cell, which="x_true")
        if x is None or x_true is None:
            raise StaleRun(f"{run.path}: cell {cell} ({row['algorithm']} alpha="
                           f"{float(row['alpha']):g}) has no stored final iterate: the run "
                           f"predates stored iterates; {_FRESH}")
        run.solutions[cell] = (np.asarray(x), np.asarray(x_true))
    return run.solutions[cell]


def _one(rows: pd.DataFrame, what: str, **where: Any) -> pd.Series | None:
    sel = rows
    for key, value in where.items():
        sel = sel[np.isclose(sel[key], value)] if isinstance(value, float) else \
            sel[sel[key] == value]
    if sel.empty:
        return None
    return sel.sort_values(["seed", "cell_id"]).iloc[0]


# -- FISTA alpha = 0.01 (Fig. 3, right) ------------------------------------------------------
def _fista(run: Run) -> tuple[pd.DataFrame, dict[str, str | float]]:
    """FISTA alpha = 0.01 on the noiseless four-scatterer problem: (history, facts).

    How far its exact LASSO solution is from x_bp is bounded from the run's own numbers:
    with ``e_b`` and ``e_l`` the final iterate's relative distances to x_bp and to
    x_lasso, ``||x_lasso - x_bp|| / ||x_bp|| >= (e_b - e_l) / (1 + e_l)`` (the triangle
    inequality, with ``||x_lasso|| <= ||x_bp|| + ||x_lasso - x_bp||``).
    """
    cells = _base(run.rows)
    row = _one(cells[cells["function"] == "fista"], "fista", preset="fig1_four", beta=0.0,
               alpha=FISTA_ALPHA)
    if row is None:
        raise StaleRun(f"{run.path}: no FISTA alpha = {FISTA_ALPHA:g} cell on the noiseless "
                       f"fig1_four problem: the run predates it in the case; {_FRESH}")
    hist = _history(run, str(row["cell_id"]))
    e_b, e_l = float(hist["err_x_bp"].iloc[-1]), float(hist["err_x_lasso"].iloc[-1])
    facts: dict[str, str | float] = {
        "lasso_status": str(row["lasso_status"]), "bp_status": str(row["bp_status"]),
        "lasso_to_bp": (e_b - e_l) / (1.0 + e_l),
    }
    return hist, facts


def _rel(a: Any, b: Any) -> float:
    if a is None or b is None:
        return math.nan
    a, b = np.asarray(a), np.asarray(b)
    return float(np.linalg.norm(a - b) / max(float(np.linalg.norm(b)), 1e-300))


def _history(run: Run, cell_id: str) -> pd.DataFrame:
    h = run.history[run.history["cell_id"].astype(str) == cell_id]
    return h.sort_values("iteration")


def _first_below(hist: pd.DataFrame, column: str, eps: float) -> float:
    v = hist[column].to_numpy(dtype=float)
    it = hist["iteration"].to_numpy()
    hit = np.nonzero(v <= eps)[0]
    return float(it[hit[0]]) if hit.size else math.nan


def _at(hist: pd.DataFrame, column: str, iteration: int) -> float:
    """The recorded value at the last recorded iteration <= ``iteration``."""
    h = hist[hist["iteration"] <= iteration]
    return float(h[column].iloc[-1]) if not h.empty else math.nan


def _err_column(hist: pd.DataFrame) -> str:
    return "err_x_bp" if hist["err_x_bp"].notna().any() else "err_x_true"


# -- figures --------------------------------------------------------------------------------
def _figure(width: float, height: float) -> Any:
    from ..plots import new_figure

    return new_figure(width, height)


def _save(fig: Any, path: Path) -> Path:
    from ..plots import save_png

    return save_png(fig, path)


def _imshow(ax: Any, img: np.ndarray, vmax: float, title: str) -> Any:
    """One |ρ| panel on the figures' shared scale; the image, for a colour bar."""
    image = ax.imshow(img, cmap="hot", vmin=0.0, vmax=vmax, origin="lower",
                      interpolation="nearest")
    ax.set_title(title, fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])
    return image


def _fig1(run: Run, out: Path, facts: dict[str, Any]) -> Path | None:
    rows = _base(run.rows)
    cells = []
    for preset in PRESETS:
        row = _one(rows[rows["function"] == "gelma"], "", preset=preset, beta=0.0,
                   alpha=FIG1_ALPHA, max_iter=PAPER_BUDGET)
        if row is None:
            run.notes.append(f"Fig. 1: no GeLMA alpha = 20, 300-iteration cell for {preset}")
            return None
        x, x_true = _x(run, row)
        cells.append((preset, row, x, x_true))
    grid = int(math.isqrt(cells[0][3].size))
    fig = _figure(7.5, 5.0)
    axes = fig.subplots(2, 3)
    fig2 = _figure(9.0, 2.8)
    axes2 = fig2.subplots(1, 3)
    for k, (preset, row, x, x_true) in enumerate(cells):
        vmax = float(np.max(np.abs(x_true)))
        _imshow(axes[0, k], np.abs(x_true).reshape(grid, grid), vmax, f"{preset}: true")
        _imshow(axes[1, k], np.abs(x).reshape(grid, grid), vmax,
                f"GeLMA a=20, {PAPER_BUDGET} it.")
        ax = axes2[k]
        idx = np.arange(x.size)
        ax.plot(idx, np.abs(x_true), "o", mfc="none", color="tab:blue", ms=5, label="exact")
        ax.plot(idx, np.abs(x), "x", color="tab:green", ms=4, label="GeLMA")
        ax.set_title(preset, fontsize=8)
        ax.set_xlabel("pixel", fontsize=8)
        ax.tick_params(labelsize=7)
        found, missed, ghosts = (int(row[c]) for c in ("found", "missed", "ghosts"))
        facts[preset] = dict(
            err=_rel(x, x_true), max_abs=float(np.max(np.abs(x - x_true)) / vmax),
            found=found, missed=missed, ghosts=ghosts, k=int(np.sum(x_true != 0)),
        )
    axes2[0].legend(fontsize=7)
    axes2[0].set_ylabel("|rho|", fontsize=8)
    fig.tight_layout()
    fig2.tight_layout()
    _save(fig2, out / "moscoso2012_fig2.png")
    return _save(fig, out / "moscoso2012_fig1.png")


def _fig3(run: Run, out: Path, facts: dict[str, Any]) -> Path | None:
    rows = _base(run.rows)
    gel = rows[(rows["function"] == "gelma") & (rows["preset"] == "fig1_four")
               & (rows["beta"] == 0.0)]
    if gel.empty:
        run.notes.append("Fig. 3: no noiseless fig1_four GeLMA cell")
        return None
    budget = int(gel["max_iter"].max())
    curves = {}
    for a in FIG3_ALPHAS:
        row = _one(gel, "", alpha=a, max_iter=budget)
        if row is not None:
            curves[a] = (row, _history(run, str(row["cell_id"])))
    if FIG1_ALPHA not in curves:
        run.notes.append("Fig. 3: no GeLMA alpha = 20 cell at the longest budget")
        return None
    fista_hist, fista_facts = _fista(run)
    styles = ("-", "--", "-.", ":")
    fig = _figure(9.0, 3.4)
    left, right = fig.subplots(1, 2)
    f3: dict[str, Any] = {"budget": budget, "gelma": {}, "fista": fista_facts}
    for (a, (_row, hist)), ls in zip(curves.items(), styles, strict=False):
        col = _err_column(hist)
        left.semilogy(hist["iteration"], hist[col].clip(lower=1e-17), ls, color="k",
                      label=f"GeLMA alpha={a:g}")
        f3["gelma"][a] = {
            "column": col,
            **{f"it_{e:.0e}": _first_below(hist, col, e) for e in (1e-2, 1e-4, 1e-6)},
            "at_300": _at(hist, col, PAPER_BUDGET), "final": float(hist[col].iloc[-1]),
        }
    g20 = curves[FIG1_ALPHA][1]
    col = _err_column(g20)
    right.semilogy(g20["iteration"], g20[col].clip(lower=1e-17), ":", color="k",
                   label="GeLMA alpha=20")
    right.semilogy(fista_hist["iteration"], fista_hist["err_x_bp"].clip(lower=1e-17), "-",
                   color="k", label="FISTA alpha=0.01, to x_bp")
    right.semilogy(fista_hist["iteration"], fista_hist["err_x_lasso"].clip(lower=1e-17), "-",
                   color="tab:red", label="FISTA, to its x_lasso")
    f3["fista"].update(
        at_300=_at(fista_hist, "err_x_bp", PAPER_BUDGET),
        final_bp=float(fista_hist["err_x_bp"].iloc[-1]),
        final_lasso=float(fista_hist["err_x_lasso"].iloc[-1]),
        it_lasso_1e6=_first_below(fista_hist, "err_x_lasso", 1e-6),
        it_bp_1e2=_first_below(fista_hist, "err_x_bp", 1e-2),
    )
    it20 = f3["gelma"][FIG1_ALPHA]["it_1e-06"]
    f3["fista"]["at_gelma20_1e6"] = _at(fista_hist, "err_x_bp", int(it20)) \
        if math.isfinite(it20) else math.nan
    for ax, title in ((left, "GeLMA, fig1_four, noiseless"),
                      (right, "GeLMA alpha=20 vs FISTA alpha=0.01")):
        ax.set_xlabel("iteration", fontsize=8)
        ax.set_ylabel("||rho - rho_bp|| / ||rho_bp||", fontsize=8)
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    facts["fig3"] = f3
    return _save(fig, out / "moscoso2012_fig3.png")


def _fig4_title(alpha: float, beta: float, missed: int, ghosts: int) -> str:
    return f"α = {alpha:g}, β = {beta:g}\n{missed} missed, {ghosts} ghosts"


def _fig4_grid(panels: Sequence[Sequence[tuple[np.ndarray, str] | None]], vmax: float,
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


def _fig4(run: Run, out: Path) -> Path | None:
    rows = _base(run.rows)
    rows = rows[(rows["function"] == "gelma") & (rows["preset"] == "fig1_four")
                & (rows["max_iter"] == PAPER_BUDGET) & (rows["beta"] > 0)]
    if rows.empty:
        run.notes.append("Fig. 4: no noisy GeLMA 300-iteration cell")
        return None
    seed = int(rows["seed"].min())
    panels: list[list[tuple[np.ndarray, str] | None]] = []
    vmax = 0.0
    for a in FIG4_ALPHAS:
        panels.append([])
        for b in FIG4_BETAS:
            row = _one(rows, "", alpha=a, beta=b, seed=seed)
            if row is None:
                panels[-1].append(None)
                continue
            x, x_true = _x(run, row)
            grid = int(math.isqrt(x.size))
            missed, ghosts = int(row["missed"]), int(row["ghosts"])
            vmax = max(vmax, float(np.max(np.abs(x_true))))
            panels[-1].append((np.abs(x).reshape(grid, grid), _fig4_title(a, b, missed, ghosts)))
    fig = _fig4_grid(panels, vmax, f"GeLMA, {PAPER_BUDGET} iterations, noise seed {seed}")
    return _save(fig, out / "moscoso2012_fig4.png")


# -- tables and claims -----------------------------------------------------------------------
def noise_table(run: Run) -> pd.DataFrame:
    """Support recovery over noise seeds per (budget, alpha, beta) on fig1_four, GeLMA."""
    rows = _base(run.rows)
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


def _share(table: pd.DataFrame, budget: int, alpha: float, beta: float, column: str) -> float:
    sel = table[(table["iterations"] == budget) & np.isclose(table["alpha"], alpha)
                & np.isclose(table["beta"], beta)]
    return float(sel[column].iloc[0]) if not sel.empty else math.nan


def _verdict(ok: bool | None) -> str:
    if ok is None:
        return "not checked (cells missing)"
    return "holds" if ok else "does not hold"


def _fmt(v: Any, spec: str = ".2e") -> str:
    if isinstance(v, float) and not math.isfinite(v):
        return "not reached"
    return format(v, spec) if isinstance(v, (int, float)) else str(v)


def claims(run: Run, facts: Mapping[str, Any], table: pd.DataFrame) -> list[dict[str, str]]:
    out: list[dict[str, str]] = []

    def add(n: str, words: str, setting: str, number: str, verdict: str) -> None:
        out.append(dict(claim=n, paper=words, setting=setting, ours=number, verdict=verdict))

    # Figs. 1-2
    if all(p in facts for p in PRESETS):
        ok_support = all(facts[p]["missed"] == 0 and facts[p]["ghosts"] == 0 for p in PRESETS)
        ok_refl = all(facts[p]["max_abs"] <= REFLECTIVITY_TOL for p in PRESETS)
        nums = "; ".join(
            f"{p}: {facts[p]['found']}/{facts[p]['k']} found, {facts[p]['ghosts']} ghosts, "
            f"rel. err {facts[p]['err']:.2e}, max|x-x0|/max x0 {facts[p]['max_abs']:.2e}"
            for p in PRESETS)
        add("1a", "Figs. 1-2: GeLMA recovers the positions of the scatterers exactly "
                  "(no noise, alpha=20, N_iter=300)",
            "three configurations, alpha=20, 300 iterations", nums, _verdict(ok_support))
        add("1b", "Figs. 1-2: ... and the reflectivities exactly; 'no apparent difference' "
                  "between exact and recovered vectors",
            f"max|x - x0| <= {REFLECTIVITY_TOL:g} max x0 at 300 iterations", nums,
            _verdict(ok_refl))
        base = _base(run.rows)
        long = base[(base["function"] == "gelma") & (base["beta"] == 0.0)
                    & np.isclose(base["alpha"], FIG1_ALPHA)]
        if not long.empty:
            budget = int(long["max_iter"].max())
            at_budget = {p: _one(long, "", preset=p, max_iter=budget) for p in PRESETS}
            cells = {p: r for p, r in at_budget.items() if r is not None}
            if len(cells) == len(at_budget):
                nums = "; ".join(
                    f"{p}: 1e-2 at {_fmt(float(r['iters_own_1e-02']), '.0f')}, 1e-6 at "
                    f"{_fmt(float(r['iters_own_1e-06']), '.0f')}, final {float(r['err_own']):.1e}"
                    for p, r in cells.items())
                add("1c", "Figs. 1-2 with a longer budget: exact recovery is reached",
                    f"alpha=20, iterations to reach ||x-x_bp||/||x_bp|| <= eps (budget {budget})",
                    nums, _verdict(all(float(r["err_own"]) <= 1e-6 for r in cells.values())))
    f3 = facts.get("fig3")
    if f3:
        g = f3["gelma"]
        alphas = [a for a in FIG3_ALPHAS if a in g]
        for eps in ("1e-02", "1e-04", "1e-06"):
            its = [g[a][f"it_{eps}"] for a in alphas]
            finite = all(math.isfinite(v) for v in its)
            mono = finite and all(b < a for a, b in zip(its, its[1:], strict=False))
            add(f"3a@{eps}", "Fig. 3: 'the larger the value of tau is, the faster is the "
                             "convergence rate' (alpha = 2, 5, 10, 20)",
                f"fig1_four, noiseless; iterations until ||x-x_bp||/||x_bp|| <= {eps}",
                ", ".join(f"alpha={a:g}: {_fmt(v, '.0f')}" for a, v in zip(alphas, its,
                                                                             strict=True)),
                _verdict(mono))
        finals = [g[a]["final"] for a in alphas]
        add("3b", "Fig. 3: 'for all the values of tau the algorithm achieves the exact "
                  "solution'",
            f"final error after {f3['budget']} iterations, <= 1e-6",
            ", ".join(f"alpha={a:g}: {v:.1e}" for a, v in zip(alphas, finals, strict=True)),
            _verdict(all(v <= 1e-6 for v in finals)))
        fi = f3["fista"]
        add("3c", "Fig. 3: FISTA at alpha=0.01 converges much more slowly than GeLMA at "
                  "alpha=20",
            "distance to x_bp at the iteration where GeLMA alpha=20 reaches 1e-6; and at 300",
            f"GeLMA alpha=20: 1e-6 at iteration {_fmt(g[FIG1_ALPHA]['it_1e-06'], '.0f')}; "
            f"FISTA there: {_fmt(fi['at_gelma20_1e6'])}; at 300: GeLMA "
            f"{g[FIG1_ALPHA]['at_300']:.2e}, FISTA {fi['at_300']:.2e}",
            _verdict(math.isfinite(fi["at_gelma20_1e6"]) and fi["at_gelma20_1e6"] > 1e-3))
        add("3d", "Fig. 3: 'FISTA with tau = 0.01 ||A^T b|| does not obtain the exact "
                  "solution'; it would need tau -> 0",
            f"FISTA after {f3['budget']} iterations vs x_bp and vs its own exact LASSO "
            f"solution ({fi['lasso_status']})",
            f"to x_bp {fi['final_bp']:.2e}; to x_lasso {fi['final_lasso']:.2e} (1e-6 at "
            f"iteration {_fmt(fi['it_lasso_1e6'], '.0f')}); ||x_lasso - x_bp||/||x_bp|| >= "
            f"{fi['lasso_to_bp']:.2e}",
            _verdict(fi["lasso_to_bp"] > 1e-3 and fi["final_bp"] > 1e-3))
    # Fig. 4 (paper budget)
    if not table.empty:
        b = PAPER_BUDGET
        fig4 = [
            ("4a", "alpha=2, 5% noise: 'the location of the scatterers is recovered exactly'",
             2.0, 0.05, "exact support", True),
            ("4b", "alpha=2, 10% noise: 'one scatterer is missing ... some ghost scatterers'",
             2.0, 0.1, None, None),
            ("4c", "alpha=20, 5% noise: location and reflectivities very close",
             20.0, 0.05, "exact support", True),
            ("4d", "alpha=20, 10% noise: 'we can determine the location of the four "
                   "scatterers'", 20.0, 0.1, "all 4 found", True),
            ("4e", "alpha=20, 30% noise: 'we miss the fourth scatterer'",
             20.0, 0.3, "all 4 found", False),
            ("4f", "alpha=200 (the text says 100), 5% noise: 'the location of the scatterers "
                   "is exact'", 200.0, 0.05, "exact support", True),
            ("4g", "alpha=200, 10% noise: location exact", 200.0, 0.1, "exact support", True),
            ("4h", "alpha=200, 30% noise: 'we still miss the location of one scatterer'",
             200.0, 0.3, "all 4 found", False),
        ]
        rows = _base(run.rows)
        noisy = rows[(rows["function"] == "gelma") & (rows["preset"] == "fig1_four")
                     & (rows["max_iter"] == b) & (rows["beta"] > 0)]
        for n, words, a, beta, column, want in fig4:
            if column is None:  # missing >= 1 and ghosts >= 1
                sel = noisy[np.isclose(noisy["alpha"], a) & np.isclose(noisy["beta"], beta)]
                share = float(((sel["missed"] >= 1) & (sel["ghosts"] >= 1)).mean()) \
                    if not sel.empty else math.nan
                desc = "share of seeds with >= 1 missed and >= 1 ghost"
            else:
                share = _share(table, b, a, beta, column)
                if not want:
                    share = 1.0 - share
                desc = f"share of seeds with {'' if want else 'not '}{column}"
            extra = (f"median missed {_share(table, b, a, beta, 'missed (median)'):g}, "
                     f"ghosts {_share(table, b, a, beta, 'ghosts (median)'):g}, err_x_true "
                     f"{_share(table, b, a, beta, 'err_x_true (median)'):.2f}")
            seeds = _share(table, b, a, beta, "seeds")
            add(n, "Fig. 4: " + words, f"{b} iterations, {_fmt(seeds, '.0f')} noise seeds",
                f"{desc}: {share:.0%} ({extra})",
                _verdict(None if not math.isfinite(share) else share >= MAJORITY))
        errs = [_share(table, b, a, 0.1, "err_x_true (median)") for a in FIG4_ALPHAS]
        add("4i", "Fig. 4: 'one expects the algorithm to be more stable with respect to "
                  "additive noise when tau is large'",
            f"median ||x - x0||/||x0|| at {b} iterations, beta=0.1",
            ", ".join(f"alpha={a:g}: {e:.2f}" for a, e in zip(FIG4_ALPHAS, errs, strict=True)),
            _verdict(None if not all(math.isfinite(e) for e in errs)
                     else all(y <= x for x, y in zip(errs, errs[1:], strict=False))))
    return out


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
        row300 = _one(g, "", alpha=FIG1_ALPHA, max_iter=PAPER_BUDGET)
        if row300 is not None:
            r["alpha=20, 300 it.: err_x_true"] = float(row300["err_x_true"])
            r["missed/ghosts"] = f"{int(row300['missed'])}/{int(row300['ghosts'])}"
        for a in FIG3_ALPHAS:
            row = _one(g, "", alpha=a, max_iter=longest)
            if row is not None:
                r[f"alpha={a:g}: it. to 1e-6"] = float(row["iters_own_1e-06"])
            other = _one(whole[(whole["h"] == h) & (whole["normalize"] == norm)], "", alpha=a)
            if other is not None:
                r[f"alpha={a:g}, whole-matrix step"] = float(other["iters_own_1e-06"])
        out.append(r)
    return pd.DataFrame(out)


def _md_table(df: pd.DataFrame, floatfmt: str = ".3g") -> str:
    """``df`` as a Markdown table, NaN spelled 'not reached' (the report's renderer)."""
    from ..report import markdown_table

    if df.empty:
        return "(no cells)\n"

    def spell(v: Any) -> str:
        if isinstance(v, float):
            return "not reached" if math.isnan(v) else format(v, floatfmt)
        return str(v)

    return markdown_table(df.map(spell)) + "\n"


def _timings(run: Run) -> dict[str, float]:
    """Seconds: exact truths (once per problem), algorithms (once per batched call: the
    row's ``seconds_algorithm`` is its batch's), and this module's own reading and drawing."""
    rows = run.rows
    problems = rows.drop_duplicates(["params", "seed", "beta"])
    batches = rows.drop_duplicates(["params", "seed", "beta", "algorithm"])
    return {
        "truths (per problem, summed)": float(problems["seconds_truth"].sum()),
        "algorithms (per batch, summed)": float(batches["seconds_algorithm"].sum()),
        **dict(run.seconds),
    }


def write(run_dir: str | os.PathLike[str]) -> list[Path]:
    """Write the paper's figures to ``<run_dir>/figures/`` and the claim tables to
    ``<run_dir>/moscoso2012.md``; return the paths written."""
    t_start = time.perf_counter()
    run = open_run(run_dir)
    out = run.path / FIGURES
    out.mkdir(parents=True, exist_ok=True)
    facts: dict[str, Any] = {}
    paths: list[Path] = []
    for draw in (lambda: _fig1(run, out, facts), lambda: _fig3(run, out, facts),
                 lambda: _fig4(run, out)):
        p = draw()
        if p is not None:
            paths.append(p)
            if p.name.endswith("fig1.png"):
                paths.append(out / "moscoso2012_fig2.png")
    table = noise_table(run)
    rows = claims(run, facts, table)
    run.seconds["reproduce (total)"] = time.perf_counter() - t_start
    md = [f"# {PAPER}: claims, from run `{run.path.name}`\n",
          f"Support threshold: {run.support_threshold:g} x max reflectivity.\n"]
    md += [f"- {n}\n" for n in run.notes]
    md.append("\n## Claims\n\n| # | the paper | our setting | our number | verdict |\n"
              "|---|---|---|---|---|\n")
    md += [f"| {r['claim']} | {r['paper']} | {r['setting']} | {r['ours']} | {r['verdict']} |\n"
           for r in rows]
    md.append("\n## Support recovery over noise seeds (fig1_four, GeLMA)\n\n")
    md.append(_md_table(table))
    md.append("\n## Sensitivity of the noiseless claims (fig1_four, beta = 0)\n\n")
    md.append(_md_table(sensitivity(run)))
    md.append("\n## Seconds\n\n")
    md.append(_md_table(pd.DataFrame([_timings(run)]), ".1f"))
    table_path = run.path / TABLE_FILE
    from ..files import atomic_write_text

    atomic_write_text(table_path, "".join(md))
    paths.append(table_path)
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    import argparse

    class OneLineErrors(argparse.ArgumentParser):
        def error(self, message: str) -> NoReturn:  # one line, as the main command's
            self.exit(2, f"error: {message}\n")

    parser = OneLineErrors(
        prog="python -m benchharness.reproduce.moscoso2012",
        description="Write the seed paper's figures 1-4 and its claim table from a finished "
        "run of the moscoso2012 case (python -m benchharness run moscoso2012 --out RUN_DIR); "
        "no solver runs.")
    parser.add_argument("run_dir", metavar="RUN_DIR", help="the run folder to read")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    from ..errors import BenchharnessError

    try:
        paths = write(args.run_dir)
    except BenchharnessError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for p in paths:
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
