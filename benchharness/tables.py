"""Aggregate tables of a results frame: accuracy, iterations, budgets, support, summary,
and the defaults against tuned settings.

Every table is computed from the tidy results frame (one row per cell, the columns of
``schema.RESULT_COLUMNS``), never from anything else, so a reader can recompute any
entry with pandas. Statistics "over seeds" are taken over the cells that share
``(family, instance, algorithm, alpha, beta)``; values that are missing (NaN) are left
out of a median or a maximum, and count as "not reached" in a share. The performance
profiles are :mod:`benchharness.profiles`, the shifted geometric mean
:mod:`benchharness.geomean`.

A :class:`Table` keeps its numbers (``data``) apart from their spelling
(:meth:`Table.display`) and from the tidy long form the CSV report writes
(:meth:`Table.long`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from .costs import (
    COST_SHIFTS,
    COST_UNITS,
    check_cost,
    penalized_cost,
)
from .geomean import (
    ITERATIONS_SHIFT,
    penalized_iterations,
    shifted_geometric_mean,
)
from .schema import BUDGETS, EPSILONS, budget_col, eps_label, iters_own_col

__all__ = [
    "MISSING",
    "Table",
    "groups",
    "accuracy_tables",
    "iteration_tables",
    "budget_tables",
    "support_tables",
    "summary_table",
    "tuned_table",
    "format_value",
]

#: How a missing value is spelled in rendered tables.
MISSING = "—"

#: The cells that are medians "over seeds" share these columns.
GROUP_KEYS: tuple[str, ...] = ("family", "instance", "algorithm")

#: Spelling of index levels in rendered tables.
LEVEL_LABELS: dict[str, str] = {"alpha": "α", "beta": "β", "eps": "ε", "algorithm": "algorithm",
                                "sigma": "σ"}


# -- numbers -------------------------------------------------------------------------------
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
    if level in ("alpha", "beta", "sigma"):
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
        noisy = sub[sub["err_x_bpdn"].notna()] if "err_x_bpdn" in sub else sub.iloc[:0]
        if len(noisy):  # rows sigma x alpha: the same runs, judged at each BPDN bound
            data = _pivot(noisy, ["sigma", "alpha"],
                          {"median": _median("err_x_bpdn"), "worst": _worst("err_x_bpdn")})
            out.append(Table(
                name="accuracy_err_x_bpdn",
                title=f"Final error to x_bpdn(σ) (err_x_bpdn): {_title(context, sub)}",
                data=data, kinds={"median": "error", "worst": "error"}, context=context,
            ))
        closest = (noisy[noisy["min_err_x_bpdn"].notna()] if "min_err_x_bpdn" in noisy
                   else noisy.iloc[:0])
        if len(closest):  # where an early stop would have come closest to x_bpdn(sigma)
            data = _pivot(closest, ["sigma", "alpha"], {
                "closest": _median("min_err_x_bpdn"),
                "at iteration": _median("iter_min_err_x_bpdn"),
                "final": _median("err_x_bpdn")})
            out.append(Table(
                name="closest_x_bpdn",
                title=f"Closest approach to x_bpdn(σ) (min_err_x_bpdn): {_title(context, sub)}",
                data=data, kinds={"closest": "error", "at iteration": "iterations",
                                  "final": "error"}, context=context,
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


def support_tables(df: pd.DataFrame, families: Sequence[str] | None = None) -> list[Table]:
    """Per instance and algorithm: rows α, columns β × (missed, ghosts, exact).

    Over the cells with a planted ``x_true`` (the others have no support to recover) of
    ``families`` (None: every family).
    """
    out = []
    fam = df[df["missed"].notna()]
    if families is not None:
        fam = fam[fam["family"].astype(str).isin(list(families))]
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


def summary_table(df: pd.DataFrame, epsilons: Sequence[float] = EPSILONS, *,
                  cost: str = "iterations") -> Table:
    """One row per algorithm over all its cells: success rates and shifted geometric means.

    ``cost`` (:data:`~.costs.COSTS`) is the work column: products, iterations or seconds
    (seconds are shown too when the cost is not seconds)."""
    check_cost(cost)
    work = [cost] if cost == "seconds" else [cost, "seconds"]
    kinds: dict[str, str] = {"cells": "count", "solved": "share"}
    kinds |= {f"reached {eps_label(e)}": "share" for e in epsilons}
    kinds |= {f"{c} (sgm)": COST_UNITS[c] for c in work}
    kinds |= {"bp gap (median)": "error"}
    rows = []
    names = sorted({str(a) for a in df["algorithm"]})
    for name in names:
        g = df[df["algorithm"].astype(str) == name]
        row = [float(len(g)), float(g["solved"].astype(bool).mean())]
        row += [float(g[iters_own_col(e)].notna().mean()) for e in epsilons]
        for c in work:
            values = penalized_cost(g, c)
            row.append(shifted_geometric_mean(values[values.notna()], COST_SHIFTS[c]))
        gaps = g["bp_gap"].dropna()
        row.append(float(gaps.median()) if len(gaps) else math.nan)
        rows.append(row)
    data = pd.DataFrame(rows, columns=list(kinds), index=pd.Index(names, name="algorithm"))
    thresholds = ", ".join(f"{v:g}" for v in sorted(df["solved_threshold"].unique()))
    unit = {"products": "products", "iterations": "iterations", "seconds": "s"}
    shifts = " and ".join(f"{COST_SHIFTS[c]:g} {unit[c]}" for c in work)
    note = (
        f"solved: ||x - x*||_inf / ||x*||_inf < {thresholds or '—'} against the own truth x*. "
        "≤ε: share of cells whose iterate came within ε of the own truth (err_own ≤ ε). "
        f"sgm: shifted geometric mean, shift {shifts}; an unsolved cell counts at "
        "max_iter iterations (its products and seconds scaled to max_iter iterations), as "
        "qpbenchmark counts an unsolved problem at the time limit; products: applications "
        "of A and A* (docs/peers.md). bp gap: (||x||_1 - L) / L with L the certified lower "
        "bound on ||x_bp||_1 from the iterate's dual (bp_gap; negative: ||x||_1 is below "
        "the BP optimum, as a LASSO solution's is)."
    )
    uncounted = sorted({str(a) for a in df.loc[
        df["products"].isna() & (df["iterations"].astype(int) > 0), "algorithm"]})
    if uncounted:
        note += (" Products not counted (the method worked on the entries of A without "
                 "declaring its products per iteration, bh.method(products=...)): "
                 f"{', '.join(uncounted)}; their prods (sgm) is over no cell.")
    headers = {f"reached {eps_label(e)}": f"≤{eps_label(e)}" for e in epsilons}
    headers |= {"iterations (sgm)": "iters (sgm)", "seconds (sgm)": "sec (sgm)",
                "products (sgm)": "prods (sgm)"}
    return Table(name="summary", title="Summary per algorithm", data=data, kinds=kinds,
                 note=note, headers=headers)


#: The row label of a method's cells at its defaults (an empty ``settings``).
DEFAULT_SETTINGS = "defaults"


def _common_problems(ran: Mapping[str, set[tuple[Any, ...]]]) -> tuple[set[tuple[Any, ...]],
                                                                       list[str]]:
    """The problems the settings share, and the settings kept: the defaults' (else the
    setting with the most problems) first, then each other setting, most shared problems
    first, as long as it leaves a problem in common. A setting run on other problems only
    (another alpha grid) is left out instead of emptying the comparison."""
    first = DEFAULT_SETTINGS if DEFAULT_SETTINGS in ran else max(
        ran, key=lambda k: (len(ran[k]), k))
    common, kept = set(ran[first]), [first]
    for label in sorted((k for k in ran if k != first),
                        key=lambda k: (-len(ran[k] & ran[first]), k)):
        if common & ran[label]:
            common &= ran[label]
            kept.append(label)
    return common, kept


def tuned_table(df: pd.DataFrame) -> Table | None:
    """Per family and method that ran several settings: its defaults against its best one.

    A case can sweep a method's settings (``dt = [0.5, 0.9]``); this table is how no
    method is judged by a poor default alone. Per (family, algorithm) with at least two
    settings, each is scored over the problems (instance, seed, β, α) all of them ran (a
    setting that shares none with the others is left out, :func:`_common_problems`):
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
        ran = {str(label): set(map(tuple, v[keys].itertuples(index=False, name=None)))
               for label, v in g.groupby("_settings")}
        common, kept = _common_problems(ran)
        if len(kept) < 2:
            continue
        shared = np.array([tuple(r) in common
                           for r in g[keys].itertuples(index=False, name=None)], dtype=bool)
        on = g[g["_settings"].isin(kept).to_numpy() & shared]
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
