"""Aggregate tables of a results frame: accuracy, iterations, budgets, support, summary.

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
    "penalized_iterations",
    "penalized_seconds",
    "groups",
    "accuracy_tables",
    "iteration_tables",
    "budget_tables",
    "support_tables",
    "summary_table",
    "performance_ratios",
    "format_value",
]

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
    with the smallest median error, ``last`` counting as ``max_iter``; ties go to the
    smaller budget. Budgets beyond ``max_iter`` are missing.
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
            best = math.nan
            if not np.isnan(candidates).all():
                best = amounts[int(np.nanargmin(candidates))]
            rows.append([*medians, last, best])
            index.append((float(beta), float(alpha)))
        columns = [f"at {b}" for b in budgets] + ["last", "best budget"]
        data = pd.DataFrame(
            rows, columns=columns, index=pd.MultiIndex.from_tuples(index, names=["beta", "alpha"])
        )
        kinds = {c: "error" for c in columns[:-1]} | {"best budget": "iterations"}
        out.append(Table(
            name="budgets", title=f"Median error to x_true after B iterations: "
            f"{_title(context, sub)}", data=data, kinds=kinds, context=context,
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
    kinds |= {"iterations (sgm)": "iterations", "seconds (sgm)": "seconds"}
    rows = []
    names = sorted({str(a) for a in df["algorithm"]})
    for name in names:
        g = df[df["algorithm"].astype(str) == name]
        seconds = penalized_seconds(g)
        row = [float(len(g)), float(g["solved"].astype(bool).mean())]
        row += [float(g[iters_own_col(e)].notna().mean()) for e in epsilons]
        row.append(shifted_geometric_mean(penalized_iterations(g), ITERATIONS_SHIFT))
        row.append(shifted_geometric_mean(seconds[seconds.notna()], SECONDS_SHIFT))
        rows.append(row)
    data = pd.DataFrame(rows, columns=list(kinds), index=pd.Index(names, name="algorithm"))
    thresholds = ", ".join(f"{v:g}" for v in sorted(df["solved_threshold"].unique()))
    note = (
        f"solved: ||x - x*||_inf / ||x*||_inf < {thresholds or '—'} against the own truth x*. "
        "≤ε: share of cells whose iterate came within ε of the own truth (err_own ≤ ε). "
        f"sgm: shifted geometric mean, shift {ITERATIONS_SHIFT:g} iterations and "
        f"{SECONDS_SHIFT:g} s; an unsolved cell counts at max_iter iterations "
        "(its seconds scaled to max_iter iterations), as qpbenchmark counts an unsolved "
        "problem at the time limit."
    )
    headers = {f"reached {eps_label(e)}": f"≤{eps_label(e)}" for e in epsilons}
    headers |= {"iterations (sgm)": "iters (sgm)", "seconds (sgm)": "sec (sgm)"}
    return Table(name="summary", title="Summary per algorithm", data=data, kinds=kinds,
                 note=note, headers=headers)


# -- performance profiles ------------------------------------------------------------------
PROBLEM_KEYS: tuple[str, ...] = ("family", "instance", "seed", "beta", "alpha")


def performance_ratios(df: pd.DataFrame, eps: float) -> pd.DataFrame:
    """Dolan–Moré ratios ``t_ps / min_s t_ps`` of iterations to reach ε of the own truth.

    A problem is ``(family, instance, seed, beta, alpha)``; only problems that every
    algorithm in ``df`` ran are used. Rows: problems (sorted); columns: algorithms
    (sorted); ``inf`` where the algorithm never reached ε, all ``inf`` on a problem
    no algorithm solved.
    """
    col = iters_own_col(eps)
    keys = [*PROBLEM_KEYS, "algorithm"]
    grouped = df.assign(algorithm=df["algorithm"].astype(str)).groupby(
        keys, observed=True, sort=True
    )
    ran = grouped.size().unstack("algorithm")
    t = grouped[col].min().unstack("algorithm").astype(float)
    t = t[ran.notna().all(axis=1)]
    t = t.reindex(columns=sorted(t.columns)).sort_index().fillna(math.inf)
    best = t.min(axis=1)
    ratios = t.div(best.where(np.isfinite(best)), axis=0)
    return ratios.fillna(math.inf)
