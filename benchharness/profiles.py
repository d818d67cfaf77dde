"""Dolan–Moré performance profiles of a results frame, and how to say what they are.

A solver is an algorithm, or an (algorithm, α) pair when the algorithms share no α
(:func:`profile_definition`); the cost is the products, iterations or seconds to reach ε
of the solver's own truth (:mod:`.costs`), and only the problems every solver ran count.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import pandas as pd

from .costs import check_cost, cost_to_eps
from .errors import InvalidParameter
from .tables import Table

__all__ = [
    "PROFILE_EPSILONS",
    "PROBLEM_KEYS",
    "CONFIG_PROBLEM_KEYS",
    "PROFILE_BY",
    "MAX_PROFILE_ALPHAS",
    "Profiles",
    "solver_label",
    "spread",
    "profile_definition",
    "performance_ratios",
    "performance_profiles",
]

T = TypeVar("T")

#: The accuracies at which performance profiles are drawn.
PROFILE_EPSILONS: tuple[float, ...] = (1e-2, 1e-4, 1e-6)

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
#: The cost to reach ε, in a sentence, and the column it is read from.
_COST_WORDS = {"products": ("products of A and A*", "products_own_<ε>"),
               "iterations": ("iterations", "iters_own_<ε>"),
               "seconds": ("seconds", "iters_own_<ε> × seconds_per_iter")}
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
    Either way the cost is what it takes to reach ε of each solver's own truth.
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


def performance_ratios(df: pd.DataFrame, eps: float, *, by: str | None = None,
                       cost: str = "iterations") -> pd.DataFrame:
    """Dolan–Moré ratios ``t_ps / min_s t_ps`` of the cost to reach ε of the own truth.

    ``t_ps`` is the cost (:func:`.costs.cost_to_eps`: ``products_own_<eps>``,
    ``iters_own_<eps>`` or its seconds) of solver s on problem p. What a solver and a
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
    costed = df.assign(_cost=cost_to_eps(df, check_cost(cost), eps))
    t, ran, _ = _cost_table(costed, "_cost", _check_by(df, by))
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
    cost: str = "iterations"  # products, iterations or seconds (costs.COSTS)

    @property
    def heading(self) -> str:
        return "a solver is an algorithm" if self.by == "algorithm" else \
            "a solver is an (algorithm, α) pair"

    @property
    def title(self) -> str:
        per = "per algorithm" if self.by == "algorithm" else "per (algorithm, α)"
        return f"Performance profiles {per}: {self.cost} to reach ε of the own truth"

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
        words, column = _COST_WORDS[self.cost]
        out.append(
            f"The cost is the {words} to reach ε of the solver's own truth "
            f"({column}; x_bp for methods solving BP, x_lasso(τ) for LASSO methods). On "
            f"each problem a solver's ratio is its cost over the least any solver needed "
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
            f"problems on which the solver needed the fewest {self.cost} (ties count for "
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
                         by: str | None = None, cost: str = "iterations") -> Profiles:
    """The performance profiles of ``df`` at each ε, with the definition they use
    (``by``, default :func:`profile_definition`), the cost they count (``cost``,
    :data:`.costs.COSTS`) and, when there are none, why."""
    by = _check_by(df, by)
    check_cost(cost)
    alphas = _alpha_grids(df) if len(df) else {}
    t, ran, left = _cost_table(df, "iterations", by) if len(df) else (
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
    ratios = {} if skipped else {float(e): performance_ratios(df, e, by=by, cost=cost)
                                 for e in epsilons}
    return Profiles(
        by=by, ratios=ratios, solvers=tuple(str(c) for c in t.columns),
        left_out=tuple(solver_label(a, x) for a, x in left), problems=int(shared.sum()),
        unshared=len(unshared), unshared_instances=instances, alphas=alphas,
        shared_alphas=shared_alphas, skipped=skipped, cost=cost,
    )
