"""Every claim of section 3 with our number and a verdict, judged from the facts alone.

Verdict rules (stated once, used for every row): exact recovery of Figs. 1-2 holds when
every configuration has its support exactly and ``max |x - x_true| <= 1e-2 max x_true``;
a Fig. 4 statement about one (alpha, beta) holds when it is true for at least half of
the noise seeds (the share is always printed).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from .facts import EPSILONS, Facts, Fig3, Recovery
from .settings import FIG1_ALPHA, FIG3_ALPHAS, FIG4_ALPHAS, MAJORITY, PAPER_BUDGET, REFLECTIVITY_TOL

__all__ = ["claims", "Claim"]

#: One row of the claim table: claim, paper, setting, ours, verdict.
Claim = dict[str, str]

#: Fig. 4's statements: number, the paper's words, alpha, beta, the noise table's column
#: that decides (None: >= 1 missed and >= 1 ghost), and whether it should hold.
FIG4_STATEMENTS: tuple[tuple[str, str, float, float, str | None, bool | None], ...] = (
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
)


def _claim(n: str, words: str, setting: str, number: str, verdict: str) -> Claim:
    return dict(claim=n, paper=words, setting=setting, ours=number, verdict=verdict)


def _verdict(ok: bool | None) -> str:
    if ok is None:
        return "not checked (cells missing)"
    return "holds" if ok else "does not hold"


def _fmt(v: Any, spec: str = ".2e") -> str:
    if isinstance(v, float) and not math.isfinite(v):
        return "not reached"
    return format(v, spec) if isinstance(v, (int, float)) else str(v)


def _share(table: pd.DataFrame, budget: int, alpha: float, beta: float, column: str) -> float:
    sel = table[(table["iterations"] == budget) & np.isclose(table["alpha"], alpha)
                & np.isclose(table["beta"], beta)]
    return float(sel[column].iloc[0]) if not sel.empty else math.nan


def _figs_1_2(recovery: dict[str, Recovery], long_budget: Any) -> list[Claim]:
    ok_support = all(r.missed == 0 and r.ghosts == 0 for r in recovery.values())
    ok_refl = all(r.max_abs <= REFLECTIVITY_TOL for r in recovery.values())
    nums = "; ".join(
        f"{p}: {r.found}/{r.k} found, {r.ghosts} ghosts, rel. err {r.err:.2e}, "
        f"max|x-x0|/max x0 {r.max_abs:.2e}" for p, r in recovery.items())
    out = [
        _claim("1a", "Figs. 1-2: GeLMA recovers the positions of the scatterers exactly "
                     "(no noise, alpha=20, N_iter=300)",
               "three configurations, alpha=20, 300 iterations", nums, _verdict(ok_support)),
        _claim("1b", "Figs. 1-2: ... and the reflectivities exactly; 'no apparent difference' "
                     "between exact and recovered vectors",
               f"max|x - x0| <= {REFLECTIVITY_TOL:g} max x0 at 300 iterations", nums,
               _verdict(ok_refl)),
    ]
    if long_budget is not None:
        budget, cells = long_budget
        nums = "; ".join(
            f"{p}: 1e-2 at {_fmt(float(r['iters_own_1e-02']), '.0f')}, 1e-6 at "
            f"{_fmt(float(r['iters_own_1e-06']), '.0f')}, final {float(r['err_own']):.1e}"
            for p, r in cells.items())
        out.append(_claim(
            "1c", "Figs. 1-2 with a longer budget: exact recovery is reached",
            f"alpha=20, iterations to reach ||x-x_bp||/||x_bp|| <= eps (budget {budget})",
            nums, _verdict(all(float(r["err_own"]) <= 1e-6 for r in cells.values()))))
    return out


def _fig_3(f3: Fig3) -> list[Claim]:
    g = f3.gelma
    alphas = [a for a in FIG3_ALPHAS if a in g]
    out = []
    for eps in EPSILONS:
        its = [g[a].reached[eps] for a in alphas]
        finite = all(math.isfinite(v) for v in its)
        mono = finite and all(b < a for a, b in zip(its, its[1:], strict=False))
        out.append(_claim(
            f"3a@{eps:.0e}", "Fig. 3: 'the larger the value of tau is, the faster is the "
                             "convergence rate' (alpha = 2, 5, 10, 20)",
            f"fig1_four, noiseless; iterations until ||x-x_bp||/||x_bp|| <= {eps:.0e}",
            ", ".join(f"alpha={a:g}: {_fmt(v, '.0f')}" for a, v in zip(alphas, its, strict=True)),
            _verdict(mono)))
    finals = [g[a].final for a in alphas]
    out.append(_claim(
        "3b", "Fig. 3: 'for all the values of tau the algorithm achieves the exact solution'",
        f"final error after {f3.budget} iterations, <= 1e-6",
        ", ".join(f"alpha={a:g}: {v:.1e}" for a, v in zip(alphas, finals, strict=True)),
        _verdict(all(v <= 1e-6 for v in finals))))
    fi, g20 = f3.fista, g[FIG1_ALPHA]
    out.append(_claim(
        "3c", "Fig. 3: FISTA at alpha=0.01 converges much more slowly than GeLMA at alpha=20",
        "distance to x_bp at the iteration where GeLMA alpha=20 reaches 1e-6; and at 300",
        f"GeLMA alpha=20: 1e-6 at iteration {_fmt(g20.reached[1e-6], '.0f')}; "
        f"FISTA there: {_fmt(fi.at_gelma20_1e6)}; at 300: GeLMA "
        f"{g20.at_paper_budget:.2e}, FISTA {fi.at_paper_budget:.2e}",
        _verdict(math.isfinite(fi.at_gelma20_1e6) and fi.at_gelma20_1e6 > 1e-3)))
    out.append(_claim(
        "3d", "Fig. 3: 'FISTA with tau = 0.01 ||A^T b|| does not obtain the exact "
              "solution'; it would need tau -> 0",
        f"FISTA after {f3.budget} iterations vs x_bp and vs its own exact LASSO "
        f"solution ({fi.lasso_status})",
        f"to x_bp {fi.final_bp:.2e}; to x_lasso {fi.final_lasso:.2e} (1e-6 at "
        f"iteration {_fmt(fi.lasso_reached_1e6, '.0f')}); ||x_lasso - x_bp||/||x_bp|| >= "
        f"{fi.lasso_to_bp:.2e}",
        _verdict(fi.lasso_to_bp > 1e-3 and fi.final_bp > 1e-3)))
    return out


def _fig_4(table: pd.DataFrame, noisy: pd.DataFrame) -> list[Claim]:
    b = PAPER_BUDGET
    out = []
    for n, words, a, beta, column, want in FIG4_STATEMENTS:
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
        out.append(_claim(n, "Fig. 4: " + words, f"{b} iterations, {_fmt(seeds, '.0f')} noise "
                          "seeds", f"{desc}: {share:.0%} ({extra})",
                          _verdict(None if not math.isfinite(share) else share >= MAJORITY)))
    errs = [_share(table, b, a, 0.1, "err_x_true (median)") for a in FIG4_ALPHAS]
    out.append(_claim(
        "4i", "Fig. 4: 'one expects the algorithm to be more stable with respect to "
              "additive noise when tau is large'",
        f"median ||x - x0||/||x0|| at {b} iterations, beta=0.1",
        ", ".join(f"alpha={a:g}: {e:.2f}" for a, e in zip(FIG4_ALPHAS, errs, strict=True)),
        _verdict(None if not all(math.isfinite(e) for e in errs)
                 else all(y <= x for x, y in zip(errs, errs[1:], strict=False)))))
    return out


def claims(facts: Facts) -> list[Claim]:
    """The claim table's rows, Figs. 1-2, then 3, then 4 (those the run has cells for)."""
    out: list[Claim] = []
    if facts.recovery is not None:
        out += _figs_1_2(facts.recovery, facts.long_budget)
    if facts.fig3 is not None:
        out += _fig_3(facts.fig3)
    if not facts.noise.empty:
        out += _fig_4(facts.noise, facts.noisy)
    return out
