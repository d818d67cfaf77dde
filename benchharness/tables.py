"""Aggregate tables of a results frame: accuracy, iterations, budgets, support, summary,
and Dolan–Moré performance profiles (:func:`performance_profiles`).

Every table is computed from the tidy results frame (one row per cell, the columns of
``schema.RESULT_COLUMNS``), never from anything else, so a reader can recompute any
entry with pandas. Statistics "over seeds" are taken over the cells that share
``(family, instance, algorithm, alpha, beta)``; values that are missing (NaN) are left
out of a median or a maximum, and count as "not reached" in a share.

A :class:`Table` keeps its numbers (``data``) apart from their spelling
(:meth:`Table.display`) and from the tidy long form the CSV report writes
(:meth:`Table.long`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
import pandas as pd

from .errors import InvalidParameter
from .schema import BUDGETS, EPSILONS, budget_col, eps_label, iters_own_col

__all__ = [
    "ITERATIONS_SHIFT",
    "SECONDS_SHIFT",
    "PROFILE_EPSILONS",
    "MISSING",
    "Table",
    "shifted_geometric_mean",
    "spread",
    "penalized_iterations",
    "penalized_seconds",
    "groups",
    "accuracy_tables",
    "iteration_tables",
    "budget_tables",
    "support_tables",
    "summary_table",
    "PROBLEM_KEYS",
    "CONFIG_PROBLEM_KEYS",
    "PROFILE_BY",
    "MAX_PROFILE_ALPHAS",
    "Profiles",
    "solver_label",
    "profile_definition",
    "performance_ratios",
    "performance_profiles",
    "format_value",
]

T = TypeVar("T")

#: Shift of the shifted geometric mean of iteration counts (in iterations).
ITERATIONS_SHIFT = 10.0
#: Shift of the shifted geometric mean of seconds: one millisecond, about the cost of
#: the cheapest cells; differences below it are mostly timer noise.
SECONDS_SHIFT = 1e-3
#: The accuracies at which performance profiles are drawn.
PROFILE_EPSILONS: tuple[float, ...] = (1e-2, 1e-4, 1e-6)

#: How a missing value is spelled in rendered tables.
MISSING = "—"

#: The cells that are medians "over seeds" share these columns.
GROUP_KEYS: tuple[str, ...] = ("family", "instance", "algorithm")

#: Spelling of index levels in rendered tables.
LEVEL_LABELS: dict[str, str] = {"alpha": "α", "beta": "β", "eps": "ε", "algorithm": "algorithm"}


# -- numbers -------------------------------------------------------------------------------
def shifted_geometric_mean(values: Iterable[float], shift: float) -> float:
    """``exp(mean(log(v + shift))) - shift`` of non-negative ``values``.

    The shifted geometric mean of benchmarks for optimization software (qpbenchmark's
    ``shgeom``): unlike the arithmetic mean it is not ruled by a few large values, and
    unlike the geometric mean not by a few tiny ones. Negative or NaN values are refused
    (they are not costs); the shift must be positive. NaN for no values.
    """
    if not (isinstance(shift, (int, float)) and math.isfinite(shift) and shift > 0):
        raise InvalidParameter(f"the shift of a shifted geometric mean must be > 0, got {shift!r}")
    v = np.asarray(list(values), dtype=float)
    if np.isnan(v).any():
        raise InvalidParameter(
            f"cannot compute a shifted geometric mean of NaN ({int(np.isnan(v).sum())} values)"
        )
    if (v < 0).any():
        raise InvalidParameter(
            f"cannot compute a shifted geometric mean of negative values: {v[v < 0].tolist()}"
        )
    if v.size == 0:
        return math.nan
    return float(np.exp(np.mean(np.log(v + shift))) - shift)


def penalized_iterations(df: pd.DataFrame) -> pd.Series:
    """Iterations per cell, with unsolved cells counted at ``max_iter``.

    As qpbenchmark counts an unsolved problem at the time limit: a method may not look
    fast by stopping early on a problem it did not solve.
    """
    solved = df["solved"].astype(bool)
    return df["iterations"].astype(float).where(solved, df["max_iter"].astype(float))


def penalized_seconds(df: pd.DataFrame) -> pd.Series:
    """``seconds_algorithm`` per cell; an unsolved cell counts at ``max_iter`` iterations.

    Unsolved: ``seconds_algorithm * max_iter / max(iterations, 1)``, the time ``max_iter``
    iterations take at the cell's measured rate.
    """
    solved = df["solved"].astype(bool)
    sec = df["seconds_algorithm"].astype(float)
    rate = sec / df["iterations"].astype(float).clip(lower=1.0)
    return sec.where(solved, rate * df["max_iter"].astype(float))


def format_value(value: object, kind: str) -> str:
    """The spelling of one number in a rendered table (``MISSING`` for NaN/NA)."""
    if value is None or value is pd.NA:
        return MISSING
    v = float(value)  # type: ignore[arg-type]
    if math.isnan(v):
        return MISSING
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if kind == "error":
        return f"{v:.2e}"
    if kind in ("iterations", "count"):
        return f"{v:.0f}" if v == round(v) else f"{v:.1f}"
    if kind == "share":
        p = 100.0 * v
        return f"{p:.0f}%" if abs(p - round(p)) < 1e-9 else f"{p:.1f}%"
    if kind == "seconds":
        return f"{v:.3g}"
    if kind == "eps":
        return eps_label(v)
    if kind == "param":
        return f"{v:g}"
    if kind == "ratio":
        return f"{v:.2f}"
    raise ValueError(f"unknown value kind {kind!r}")


def _format_key(level: str, value: object) -> str:
    if level == "eps":
        return format_value(value, "eps")
    if level in ("alpha", "beta"):
        return format_value(value, "param")
    return str(value)


# -- the table -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Table:
    """One aggregate table.

    ``data`` is numeric: its index holds the row keys (levels among ``eps``, ``beta``,
    ``alpha``, ``algorithm``), its columns either ``(beta, statistic)`` pairs or plain
    statistic names. ``kinds`` maps each statistic to how it is spelled
    (:func:`format_value`); ``context`` names the family/instance/algorithm it covers.
    """

    name: str
    title: str
    data: pd.DataFrame
    kinds: Mapping[str, str]
    context: Mapping[str, str] = field(default_factory=dict)
    note: str = ""
    #: shorter spellings of statistics in rendered headers (the data keeps the names)
    headers: Mapping[str, str] = field(default_factory=dict)

    def _statistic(self, col: object) -> str:
        return str(col[1]) if isinstance(col, tuple) else str(col)

    def column_labels(self) -> list[str]:
        """Flat labels of the value columns, e.g. ``'β=0.05 median'``."""
        h = self.headers
        return [
            f"β={format_value(c[0], 'param')} {h.get(c[1], c[1])}" if isinstance(c, tuple)
            else h.get(str(c), str(c))
            for c in self.data.columns
        ]

    def display(self) -> pd.DataFrame:
        """The table as strings: key columns first, then the value columns, as rendered."""
        levels = [str(n) for n in self.data.index.names]
        out: dict[str, list[str]] = {}
        for i, level in enumerate(levels):
            keys = self.data.index.get_level_values(i)
            out[LEVEL_LABELS.get(level, level)] = [_format_key(level, k) for k in keys]
        for label, col in zip(self.column_labels(), self.data.columns, strict=True):
            kind = self.kinds[self._statistic(col)]
            out[label] = [format_value(v, kind) for v in self.data[col]]
        return pd.DataFrame(out, dtype=object)

    def long(self) -> pd.DataFrame:
        """The tidy form: one row per number, with the table's name and context."""
        parts = []
        for col in self.data.columns:
            part = self.data[col].astype(float).rename("value").reset_index()
            if isinstance(col, tuple):
                part["beta"] = float(col[0])
            part["statistic"] = self._statistic(col)
            parts.append(part)
        if not parts:
            return pd.DataFrame(columns=["table", "statistic", "value"])
        out = pd.concat(parts, ignore_index=True)
        out.insert(0, "table", self.name)
        for i, (key, value) in enumerate(sorted(self.context.items())):
            out.insert(1 + i, key, value)
        return out


# -- grouping ------------------------------------------------------------------------------
def groups(df: pd.DataFrame) -> list[tuple[dict[str, str], pd.DataFrame]]:
    """``(family, instance, algorithm)`` groups of ``df``, sorted by those names."""
    out = []
    for key, sub in df.groupby(list(GROUP_KEYS), observed=True, sort=False):
        context = {k: str(v) for k, v in zip(GROUP_KEYS, key, strict=True)}
        out.append((context, sub))
    return sorted(out, key=lambda item: tuple(item[0][k] for k in GROUP_KEYS))


def _own_truth(sub: pd.DataFrame) -> str:
    return ", ".join(sorted({str(v) for v in sub["own_truth"]}))


def _title(context: Mapping[str, str], sub: pd.DataFrame) -> str:
    return f"{context['instance']} · {context['algorithm']} (own truth {_own_truth(sub)})"


Statistic = Callable[[pd.DataFrame], float]


def _pivot(sub: pd.DataFrame, rows: Sequence[str], stats: Mapping[str, Statistic]) -> pd.DataFrame:
    """Rows ``rows``, columns ``(beta, statistic)``: each statistic of each (rows, beta) group."""
    keys = [*rows, "beta"]
    values: dict[tuple[float, str], dict[tuple[object, ...], float]] = {}
    index: list[tuple[object, ...]] = []
    for key, g in sub.groupby(keys, observed=True, sort=True):
        row, beta = tuple(key[:-1]), float(key[-1])
        if row not in index:
            index.append(row)
        for name, fn in stats.items():
            values.setdefault((beta, name), {})[row] = fn(g)
    index.sort()
    columns = sorted(values, key=lambda c: (c[0], list(stats).index(c[1])))
    labels = (pd.MultiIndex.from_tuples(index, names=list(rows)) if len(rows) > 1
              else pd.Index([r[0] for r in index], name=rows[0]))
    data = pd.DataFrame(
        {c: [values[c].get(r, math.nan) for r in index] for c in columns}, index=labels
    )
    data.columns = pd.MultiIndex.from_tuples(columns, names=["beta", "statistic"])
    return data


def _median(col: str) -> Statistic:
    return lambda g: float(g[col].astype(float).median())


def _worst(col: str) -> Statistic:
    return lambda g: float(g[col].astype(float).max())


def _share_present(col: str) -> Statistic:
    return lambda g: float(g[col].notna().mean())


# -- the tables ----------------------------------------------------------------------------
_ACCURACY = {
    "err_own": "Final error to the own truth (err_own)",
    "err_x_true": "Final error to x_true (err_x_true)",
}


def accuracy_tables(df: pd.DataFrame) -> list[Table]:
    """Per group and reference: rows α, columns β × (median, worst) over seeds."""
    out = []
    for context, sub in groups(df):
        for col, what in _ACCURACY.items():
            if sub[col].isna().all():
                continue
            data = _pivot(sub, ["alpha"], {"median": _median(col), "worst": _worst(col)})
            out.append(Table(
                name=f"accuracy_{col}", title=f"{what}: {_title(context, sub)}", data=data,
                kinds={"median": "error", "worst": "error"}, context=context,
            ))
    return out


def iteration_tables(df: pd.DataFrame, epsilons: Sequence[float] = EPSILONS) -> list[Table]:
    """Per group: rows (ε, α), columns β × (median iterations to ε, share that reached ε).

    The median is over the seeds whose run reached ε (``iters_own_<eps>`` present);
    ``reached`` is their share of all seeds.
    """
    out = []
    for context, sub in groups(df):
        parts = {
            eps: _pivot(sub, ["alpha"], {
                "median": _median(iters_own_col(eps)),
                "reached": _share_present(iters_own_col(eps)),
            })
            for eps in epsilons
        }
        data = pd.concat(parts, names=["eps"])
        out.append(Table(
            name="iterations", title=f"Iterations to reach ε of the own truth: "
            f"{_title(context, sub)}", data=data,
            kinds={"median": "iterations", "reached": "share"}, context=context,
        ))
    return out


def budget_tables(df: pd.DataFrame, budgets: Sequence[int] = BUDGETS) -> list[Table]:
    """Per group: rows (β, α), columns the median error to x_true after each budget.

    ``last`` is the final iterate's error (``err_x_true``); ``best budget`` is the budget
    with the smallest median error, ``last`` counting as ``max_iter``, compared at the
    printed precision (``format_value``: differences below it are no evidence), and
    ``tied`` how many budgets print that least error (1: a clear best; more: a tie, and
    ``best budget`` the smallest of them). Budgets beyond ``max_iter`` are missing.
    """
    out = []
    for context, sub in groups(df):
        if sub["err_x_true"].isna().all():
            continue
        rows = []
        index = []
        for (beta, alpha), g in sub.groupby(["beta", "alpha"], observed=True, sort=True):
            medians = [float(g[budget_col(b)].astype(float).median()) for b in budgets]
            last = float(g["err_x_true"].astype(float).median())
            candidates = np.array([*medians, last])
            amounts = [*map(float, budgets), float(g["max_iter"].max())]
            best, tied = math.nan, math.nan
            if not np.isnan(candidates).all():
                shown = [float(format_value(c, "error")) if math.isfinite(c) else c
                         for c in candidates]  # what the reader sees, e.g. 1.23e-04
                least = np.nanmin(shown)
                ties = [a for a, s in zip(amounts, shown, strict=True) if s == least]
                best, tied = min(ties), float(len(ties))
            rows.append([*medians, last, best, tied])
            index.append((float(beta), float(alpha)))
        columns = [f"at {b}" for b in budgets] + ["last", "best budget", "tied"]
        data = pd.DataFrame(
            rows, columns=columns, index=pd.MultiIndex.from_tuples(index, names=["beta", "alpha"])
        )
        kinds = {c: "error" for c in columns[:-2]} | {"best budget": "iterations",
                                                       "tied": "count"}
        out.append(Table(
            name="budgets", title=f"Median error to x_true after B iterations: "
            f"{_title(context, sub)}", data=data, kinds=kinds, context=context,
            note="best budget: the one with the least median error as printed (last counts "
            "as max_iter); tied: how many budgets print that same least error (1: a clear "
            "best; more: a tie, and best budget is the smallest of them).",
        ))
    return out


def support_tables(df: pd.DataFrame, family: str = "array_imaging") -> list[Table]:
    """Per algorithm on ``family``: rows α, columns β × (missed, ghosts, exact)."""
    out = []
    fam = df[(df["family"].astype(str) == family) & df["missed"].notna()]
    for context, sub in groups(fam):
        data = _pivot(sub, ["alpha"], {
            "missed": _median("missed"),
            "ghosts": _median("ghosts"),
            "exact": lambda g: float(g["exact_support"].astype(float).mean()),
        })
        sizes = ", ".join(f"{v:g}" for v in sorted(sub["true_support"].astype(float).unique()))
        thresholds = ", ".join(f"{v:g}" for v in sorted(sub["support_threshold"].unique()))
        out.append(Table(
            name="support", title=f"Support recovery: {_title(context, sub)}", data=data,
            kinds={"missed": "count", "ghosts": "count", "exact": "share"},
            context=context,
            note=f"x_true has {sizes} nonzeros; threshold r = {thresholds} × max|x_true|. "
            "missed and ghosts are medians over seeds, exact the share of seeds with "
            "exactly the true support.",
        ))
    return out


def summary_table(df: pd.DataFrame, epsilons: Sequence[float] = EPSILONS) -> Table:
    """One row per algorithm over all its cells: success rates and shifted geometric means."""
    kinds: dict[str, str] = {"cells": "count", "solved": "share"}
    kinds |= {f"reached {eps_label(e)}": "share" for e in epsilons}
    kinds |= {"iterations (sgm)": "iterations", "seconds (sgm)": "seconds",
              "bp gap (median)": "error"}
    rows = []
    names = sorted({str(a) for a in df["algorithm"]})
    for name in names:
        g = df[df["algorithm"].astype(str) == name]
        seconds = penalized_seconds(g)
        row = [float(len(g)), float(g["solved"].astype(bool).mean())]
        row += [float(g[iters_own_col(e)].notna().mean()) for e in epsilons]
        row.append(shifted_geometric_mean(penalized_iterations(g), ITERATIONS_SHIFT))
        row.append(shifted_geometric_mean(seconds[seconds.notna()], SECONDS_SHIFT))
        gaps = g["bp_gap"].dropna()
        row.append(float(gaps.median()) if len(gaps) else math.nan)
        rows.append(row)
    data = pd.DataFrame(rows, columns=list(kinds), index=pd.Index(names, name="algorithm"))
    thresholds = ", ".join(f"{v:g}" for v in sorted(df["solved_threshold"].unique()))
    note = (
        f"solved: ||x - x*||_inf / ||x*||_inf < {thresholds or '—'} against the own truth x*. "
        "≤ε: share of cells whose iterate came within ε of the own truth (err_own ≤ ε). "
        f"sgm: shifted geometric mean, shift {ITERATIONS_SHIFT:g} iterations and "
        f"{SECONDS_SHIFT:g} s; an unsolved cell counts at max_iter iterations "
        "(its seconds scaled to max_iter iterations), as qpbenchmark counts an unsolved "
        "problem at the time limit. bp gap: (||x||_1 - L) / L with L the certified lower "
        "bound on ||x_bp||_1 from the iterate's dual (bp_gap; negative: ||x||_1 is below "
        "the BP optimum, as a LASSO solution's is)."
    )
    headers = {f"reached {eps_label(e)}": f"≤{eps_label(e)}" for e in epsilons}
    headers |= {"iterations (sgm)": "iters (sgm)", "seconds (sgm)": "sec (sgm)"}
    return Table(name="summary", title="Summary per algorithm", data=data, kinds=kinds,
                 note=note, headers=headers)


#: The row label of a method's cells at its defaults (an empty ``settings``).
DEFAULT_SETTINGS = "defaults"


def tuned_table(df: pd.DataFrame) -> Table | None:
    """Per family and method that ran several settings: its defaults against its best one.

    A case can sweep a method's settings (``dt = [0.5, 0.9]``); this table is how no
    method is judged by a poor default alone. Per (family, algorithm) with at least two
    settings, each is scored over the problems (instance, seed, β, α) all of them ran:
    solved share and the shifted geometric mean of iterations (unsolved at
    ``max_iter``). "tuned" is the best of them (fewest iterations, then most solved),
    "default" the cells run at the method's defaults (none given) when there are any;
    ``default / tuned`` is the ratio of their iterations. None when no method ran two
    settings.
    """
    if "settings" not in df.columns:
        return None
    keys = ["instance", "seed", "beta", "alpha"]
    kinds = {"cells": "count", "solved": "share", "iterations (sgm)": "iterations",
             "default / tuned": "ratio"}
    rows, index = [], []
    labels = df["settings"].astype(str).replace("", DEFAULT_SETTINGS)
    for (family, algorithm), g in df.assign(_settings=labels).groupby(
            ["family", "algorithm"], observed=True, sort=True):
        variants = sorted(set(g["_settings"]))
        if len(variants) < 2:
            continue
        problems = [set(map(tuple, v[keys].itertuples(index=False, name=None)))
                    for _, v in g.groupby("_settings")]
        common = set.intersection(*problems)
        if not common:
            continue
        on = g[[tuple(r) in common for r in g[keys].itertuples(index=False, name=None)]]
        score = {}
        for label, v in on.groupby("_settings"):
            score[str(label)] = (
                float(len(v)), float(v["solved"].astype(bool).mean()),
                shifted_geometric_mean(penalized_iterations(v), ITERATIONS_SHIFT))
        best = min(score, key=lambda k: (score[k][2], -score[k][1], k))
        shown = [("tuned", best)]
        if DEFAULT_SETTINGS in score:
            shown.insert(0, ("default", DEFAULT_SETTINGS))
        for role, label in shown:
            cells, solved, its = score[label]
            ratio = its / score[best][2] if score[best][2] > 0 else math.nan
            rows.append([cells, solved, its, ratio])
            index.append((str(family), str(algorithm), role, label))
    if not rows:
        return None
    data = pd.DataFrame(rows, columns=list(kinds), index=pd.MultiIndex.from_tuples(
        index, names=["family", "algorithm", "role", "settings"]))
    note = ("Methods that ran several settings, per family: the cells at the method's "
            "defaults against its best setting (tuned: fewest iterations, shifted geometric "
            f"mean with shift {ITERATIONS_SHIFT:g}, unsolved cells at max_iter), over the "
            "problems every setting ran. A default is a claim: default / tuned says what "
            "it costs.")
    return Table(name="tuned", title="Defaults and tuned settings", data=data, kinds=kinds,
                 note=note)


# -- performance profiles ------------------------------------------------------------------
#: A problem when a solver is an algorithm: the algorithms ran the same α.
PROBLEM_KEYS: tuple[str, ...] = ("family", "instance", "seed", "beta", "alpha")
#: A problem when a solver is an (algorithm, α) pair: the α belongs to the solver.
CONFIG_PROBLEM_KEYS: tuple[str, ...] = ("family", "instance", "seed", "beta")
#: What a solver is: an algorithm, or an (algorithm, α) pair (see :func:`profile_definition`).
PROFILE_BY: tuple[str, ...] = ("algorithm", "algorithm_alpha")
#: At most this many α per algorithm are profiled as (algorithm, α) solvers: the
#: smallest, the largest and evenly spread ones between (3 algorithms: at most 9 curves).
MAX_PROFILE_ALPHAS = 3

_SOLVER_KEYS = {"algorithm": ("algorithm",), "algorithm_alpha": ("algorithm", "alpha")}
_PROBLEM_KEYS = {"algorithm": PROBLEM_KEYS, "algorithm_alpha": CONFIG_PROBLEM_KEYS}
_PROBLEM_WORDS = {"algorithm": "(family, instance, seed, β, α)",
                  "algorithm_alpha": "(family, instance, seed, β)"}


def solver_label(algorithm: str, alpha: float | None = None) -> str:
    """How a solver is named in ratios, legends and text: ``'gelma'`` or ``'gelma α=20'``."""
    return str(algorithm) if alpha is None else f"{algorithm} α={float(alpha):g}"


def spread(values: Sequence[T], most: int) -> list[T]:
    """At most ``most`` of sorted ``values``: the first, the last, evenly spread between
    (the α of a profile, the α and β of an image panel)."""
    if len(values) <= most:
        return list(values)
    picks = np.unique(np.linspace(0, len(values) - 1, most).round().astype(int))
    return [values[i] for i in picks]


def _with_names(df: pd.DataFrame) -> pd.DataFrame:
    return df.assign(algorithm=df["algorithm"].astype(str), alpha=df["alpha"].astype(float))


def _alpha_grids(df: pd.DataFrame) -> dict[str, tuple[float, ...]]:
    d = _with_names(df)
    return {a: tuple(sorted(set(g["alpha"]))) for a, g in d.groupby("algorithm", sort=True)}


def _configurations(df: pd.DataFrame) -> tuple[list[tuple[str, float]], list[tuple[str, float]]]:
    """The (algorithm, α) solvers profiled and those the cap leaves out, both sorted."""
    kept: list[tuple[str, float]] = []
    left: list[tuple[str, float]] = []
    for alg, alphas in _alpha_grids(df).items():
        shown = set(spread(alphas, MAX_PROFILE_ALPHAS))
        kept += [(alg, a) for a in alphas if a in shown]
        left += [(alg, a) for a in alphas if a not in shown]
    return kept, left


def _shared_algorithm_problems(df: pd.DataFrame) -> int:
    """How many (family, instance, seed, β, α) every algorithm of ``df`` ran."""
    d = _with_names(df)
    per_problem = d.groupby(list(PROBLEM_KEYS), observed=True)["algorithm"].nunique()
    return int((per_problem == d["algorithm"].nunique()).sum())


def profile_definition(df: pd.DataFrame) -> str:
    """What a solver is in the performance profiles of ``df``: the rule.

    ``"algorithm"`` when some problem ``(family, instance, seed, beta, alpha)`` was run by
    every algorithm (their α grids overlap), or when fewer than two algorithms ran: a
    solver is an algorithm, and only the problems every algorithm ran count.

    ``"algorithm_alpha"`` when two or more algorithms ran but share no such problem
    (e.g. GeLMA at α = 2..200, ISTA and FISTA at α = 0.01..0.5, where LASSO's solution is
    0 for α ≥ 1): a solver is an ``(algorithm, α)`` pair (at most
    :data:`MAX_PROFILE_ALPHAS` α per algorithm), a problem is
    ``(family, instance, seed, beta)``, and only the problems every such pair ran count.
    Either way the cost is the iterations to reach ε of each solver's own truth.
    """
    if df.empty or df["algorithm"].astype(str).nunique() < 2:
        return "algorithm"
    return "algorithm" if _shared_algorithm_problems(df) else "algorithm_alpha"


def _check_by(df: pd.DataFrame, by: str | None) -> str:
    by = profile_definition(df) if by is None else by
    if by not in PROFILE_BY:
        raise InvalidParameter(f"unknown profile solver {by!r}; one of {', '.join(PROFILE_BY)}")
    return by


def _cost_table(df: pd.DataFrame, col: str, by: str
                ) -> tuple[pd.DataFrame, pd.DataFrame, list[tuple[str, float]]]:
    """``(t, ran, left_out)``: rows every problem, columns the solvers (labels, sorted);
    ``t`` the fewest iterations to ε over duplicate cells (NaN: never reached), ``ran``
    whether the solver ran the problem; ``left_out`` the configurations the cap drops."""
    d = _with_names(df)
    left: list[tuple[str, float]] = []
    if by == "algorithm_alpha":
        kept, left = _configurations(d)
        keep = pd.MultiIndex.from_frame(d[["algorithm", "alpha"]]).isin(kept)
        d = d[keep]
    problem, solver = list(_PROBLEM_KEYS[by]), list(_SOLVER_KEYS[by])
    if d.empty:
        empty = pd.DataFrame(index=pd.MultiIndex.from_tuples([], names=problem), dtype=float)
        return empty, empty.astype(bool), left
    grouped = d.groupby([*problem, *solver], observed=True, sort=True)
    t = grouped[col].min().astype(float).unstack(solver)
    ran = grouped.size().unstack(solver).notna()
    order = sorted(t.columns)
    t, ran = t.reindex(columns=order).sort_index(), ran.reindex(columns=order).sort_index()
    labels = [solver_label(*(c if isinstance(c, tuple) else (c,))) for c in order]
    t.columns = ran.columns = pd.Index(labels, name="algorithm" if by == "algorithm" else "solver")
    return t, ran.fillna(False).astype(bool), left


def performance_ratios(df: pd.DataFrame, eps: float, *, by: str | None = None) -> pd.DataFrame:
    """Dolan–Moré ratios ``t_ps / min_s t_ps`` of iterations to reach ε of the own truth.

    ``t_ps`` is the ``iters_own_<eps>`` of solver s on problem p. What a solver and a
    problem are is ``by`` (default :func:`profile_definition` of ``df``):

    - ``"algorithm"``: a solver is an algorithm, a problem ``(family, instance, seed,
      beta, alpha)``; columns are algorithm names.
    - ``"algorithm_alpha"``: a solver is an ``(algorithm, α)`` pair (at most
      :data:`MAX_PROFILE_ALPHAS` α per algorithm, see :func:`profile_definition`), a
      problem ``(family, instance, seed, beta)``; columns are labels ``'gelma α=20'``,
      sorted by algorithm, then α.

    Only problems that every solver ran are used. Rows: problems (sorted); ``inf``
    where the solver never reached ε, all ``inf`` on a problem no solver solved.
    """
    t, ran, _ = _cost_table(df, iters_own_col(eps), _check_by(df, by))
    t = t[ran.all(axis=1)].fillna(math.inf)
    best = t.min(axis=1)
    ratios = t.div(best.where(np.isfinite(best)), axis=0)
    return ratios.fillna(math.inf)


def _alphas_text(values: Iterable[float]) -> str:
    return ", ".join(f"{a:g}" for a in values)


def _problems(n: int) -> str:
    return f"{n} problem" + ("" if n == 1 else "s")


def _list_text(items: Sequence[str], most: int = 4) -> str:
    shown = ", ".join(items[:most])
    return shown + (f" and {len(items) - most} more" if len(items) > most else "")


@dataclass(frozen=True)
class Profiles:
    """The performance profiles of a results frame, and how to say what they are.

    ``by`` is the solver definition (:func:`profile_definition`); ``ratios`` maps each ε
    to :func:`performance_ratios` (empty when ``skipped``); ``solvers`` are the column
    labels; ``left_out`` the (algorithm, α) solvers the cap leaves out; ``problems`` the
    problems every solver ran, ``unshared`` those some solver did not run (left out),
    on ``unshared_instances``; ``skipped`` says why there is no profile ('' if there is).
    """

    by: str
    ratios: Mapping[float, pd.DataFrame]
    solvers: tuple[str, ...]
    left_out: tuple[str, ...]
    problems: int
    unshared: int
    unshared_instances: tuple[str, ...]
    alphas: Mapping[str, tuple[float, ...]]
    shared_alphas: tuple[float, ...]
    skipped: str = ""

    @property
    def heading(self) -> str:
        return "a solver is an algorithm" if self.by == "algorithm" else \
            "a solver is an (algorithm, α) pair"

    @property
    def title(self) -> str:
        per = "per algorithm" if self.by == "algorithm" else "per (algorithm, α)"
        return f"Performance profiles {per}: iterations to reach ε of the own truth"

    def description(self) -> str:
        """The paragraph a report shows: the definition used, or why there is none."""
        grids = "; ".join(f"{a}: {_alphas_text(v)}" for a, v in self.alphas.items())
        if self.skipped:
            return f"No performance profile: {self.skipped}"
        if self.by == "algorithm":
            out = [
                f"Here a solver is an algorithm and a problem a {_PROBLEM_WORDS[self.by]} "
                f"that every algorithm ran (their α grids overlap): {_problems(self.problems)}, "
                f"at α = {_alphas_text(self.shared_alphas)}."
            ]
        else:
            out = [
                f"Here a solver is an (algorithm, α) pair and a problem a "
                f"{_PROBLEM_WORDS[self.by]} that every pair ran, because no α was run by "
                f"every algorithm ({grids}): {_problems(self.problems)}."
            ]
        out.append(
            "The cost is the iterations to reach ε of the solver's own truth "
            "(iters_own_<ε>; x_bp for GeLMA, x_lasso(τ) for ISTA and FISTA). On each "
            "problem a solver's ratio is its iterations over the fewest any solver needed "
            "(∞ when it never reached ε); ρ(r) is the share of problems on which its ratio "
            "is at most r (Dolan and Moré; r, not the regularization τ)."
        )
        if self.by == "algorithm_alpha":
            out.append(
                "The pairs solve different problems (BP, or LASSO at their own τ): the "
                "profile compares how fast each reaches the solution of its own problem, "
                "not how close it comes to x_true."
            )
            if self.left_out:
                out.append(
                    f"At most {MAX_PROFILE_ALPHAS} α per algorithm are profiled (the "
                    "smallest, the largest and evenly spread ones between; the ratios are "
                    f"among these): left out {self._left_out_text()}."
                )
        if self.unshared:
            where = f" (on {_list_text(self.unshared_instances)})" if \
                self.unshared_instances else ""
            are = "is" if self.unshared == 1 else "are"
            out.append(f"{_problems(self.unshared)} that not every solver ran {are} left "
                       f"out{where}.")
        return " ".join(out)

    def _left_out_text(self) -> str:
        dropped = set(self.left_out)
        parts = [(a, [x for x in v if solver_label(a, x) in dropped])
                 for a, v in self.alphas.items()]
        return "; ".join(f"{a} α = {_alphas_text(xs)}" for a, xs in parts if xs)

    def table(self) -> Table | None:
        """Per ε and solver: ρ(1) (best), ρ(2) and ρ(∞) (reached); None when skipped."""
        if self.skipped:
            return None
        keys = _SOLVER_KEYS[self.by]
        rows, index = [], []
        names = dict(zip(self.solvers, self.solver_keys(), strict=True))
        for eps, ratios in self.ratios.items():
            for label in ratios.columns:
                r = ratios[label].to_numpy(dtype=float)
                rows.append([float(np.mean(r <= 1.0)), float(np.mean(r <= 2.0)),
                             float(np.mean(np.isfinite(r)))])
                index.append((float(eps), *names[str(label)]))
        columns = ["best", "within 2x", "reached"]
        data = pd.DataFrame(rows, columns=columns,
                            index=pd.MultiIndex.from_tuples(index, names=["eps", *keys]))
        return Table(
            name="profile", title=f"Performance profile summary ({self.heading})",
            data=data, kinds=dict.fromkeys(columns, "share"),
            headers={"best": "best ρ(1)", "within 2x": "≤2× best ρ(2)",
                     "reached": "reached ε ρ(∞)"},
            note=f"Over the {_problems(self.problems)} every solver ran. best: share of "
            "problems on which the solver needed the fewest iterations (ties count for "
            "each); ≤2× best: within twice the fewest; reached ε: share on which it "
            "reached ε at all.",
        )

    def solver_keys(self) -> list[tuple[Any, ...]]:
        """Per solver (in ``solvers`` order) its ``(algorithm,)`` or ``(algorithm, α)``."""
        if self.by == "algorithm":
            return [(s,) for s in self.solvers]
        labels = {solver_label(a, x): (a, x) for a, v in self.alphas.items() for x in v}
        return [labels[s] for s in self.solvers]


def performance_profiles(df: pd.DataFrame, epsilons: Sequence[float] = PROFILE_EPSILONS, *,
                         by: str | None = None) -> Profiles:
    """The performance profiles of ``df`` at each ε, with the definition they use
    (``by``, default :func:`profile_definition`) and, when there are none, why."""
    by = _check_by(df, by)
    alphas = _alpha_grids(df) if len(df) else {}
    t, ran, left = _cost_table(df, iters_own_col(PROFILE_EPSILONS[0]), by) if len(df) else (
        pd.DataFrame(), pd.DataFrame(dtype=bool), [])
    shared = ran.all(axis=1) if len(ran) else pd.Series(dtype=bool)
    unshared = ran[~shared] if len(ran) else ran
    instances = tuple(sorted({str(k[1]) for k in unshared.index})) if len(unshared) else ()
    shared_alphas: tuple[float, ...] = ()
    if by == "algorithm" and len(ran):
        shared_alphas = tuple(sorted({float(k[-1]) for k in ran[shared].index}))
    skipped = ""
    if not alphas:
        skipped = "there are no cells."
    elif len(alphas) < 2:
        (alg,) = alphas
        skipped = (f"only one algorithm ran ({alg}), and a profile compares algorithms "
                   "(the iteration tables compare its α).")
    elif not shared.any():
        what = "algorithm" if by == "algorithm" else "(algorithm, α) pair profiled"
        skipped = (f"no {_PROBLEM_WORDS[by]} was run by every {what} "
                   f"({'; '.join(f'{a}: α = {_alphas_text(v)}' for a, v in alphas.items())}).")
    ratios = {} if skipped else {float(e): performance_ratios(df, e, by=by) for e in epsilons}
    return Profiles(
        by=by, ratios=ratios, solvers=tuple(str(c) for c in t.columns),
        left_out=tuple(solver_label(a, x) for a, x in left), problems=int(shared.sum()),
        unshared=len(unshared), unshared_instances=instances, alphas=alphas,
        shared_alphas=shared_alphas, skipped=skipped,
    )
