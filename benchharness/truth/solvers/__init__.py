"""The solvers behind a truth: the vendor wrappers, the table of who solves what, and
``SolveOutcome``, what one call returned in a vendor-neutral form.

Modules: :mod:`.cvxpy_` (the primary, CVXPY + Clarabel), :mod:`.clarabel_` (Clarabel
on our own SOCP), :mod:`.highs_` (HiGHS on the LP split), :mod:`.osqp_` (OSQP on the
QP split), :mod:`.lars_` (the LASSO homotopy to tau = 0), :mod:`.spgl1_` (SPGL1's
root finding on the Pareto curve, for BPDN). Every backend maps its vendor
status onto ``OUTCOME_STATUSES`` and counts its calls, so a test can prove that a
cached truth did no solve (:func:`solve_counts`).

The primary is CVXPY + Clarabel. The second solver must differ in algorithm or at
least in formulation path; ``"auto"`` picks the first entry of :data:`SECOND` that
fits the problem:

==============  ==========================  ==========================================
problem         second solver (``auto``)    why
==============  ==========================  ==========================================
real BP         ``highs`` (simplex, LP)     different algorithm; exact vertex
                ``lars`` (homotopy)         ``auto`` under column generation: a pivoting
                                            path, cheap for sparse solutions
complex BP      ``clarabel`` (direct SOCP)  no complex LP solver; own canonicalization
real LASSO      ``osqp`` (ADMM + polish)    different algorithm; exact after polishing
                ``lars`` (homotopy)         ``auto`` of ``bh.truth.lasso``: one path for
                                            every tau, exact between its kinks
complex LASSO   ``clarabel`` (direct SOCP)  as complex BP
BPDN            ``clarabel`` (direct SOCP)  own canonicalization, on the working set
                ``spgl1`` (SPG + Newton)    by name: first-order, all columns, no cone;
                                            fails on the ill-conditioned imaging matrix
==============  ==========================  ==========================================
"""

from __future__ import annotations

import importlib.metadata
from collections import Counter
from dataclasses import dataclass
from functools import cache

import numpy as np

from ...errors import InvalidParameter

__all__ = [
    "PRIMARY",
    "SECOND",
    "resolve_primary",
    "resolve_second",
    "OUTCOME_STATUSES",
    "SolveOutcome",
    "count_solve",
    "solve_counts",
    "versions",
    "version_of",
]


#: Primary solvers by name.
PRIMARY: dict[str, str] = {"clarabel": "CVXPY + Clarabel (interior point)"}

#: Second solvers by name -> the (kind, is_complex) they handle, in ``auto`` order.
SECOND: dict[str, tuple[tuple[str, bool], ...]] = {
    "highs": (("bp", False),),
    "osqp": (("lasso", False),),
    "clarabel": (("bp", False), ("bp", True), ("lasso", False), ("lasso", True),
                 ("bpdn", False), ("bpdn", True)),
    "lars": (("bp", False), ("lasso", False)),
    "spgl1": (("bpdn", False), ("bpdn", True)),
}


def resolve_primary(name: str) -> str:
    if name not in PRIMARY:
        raise InvalidParameter(
            f"unknown truth solver {name!r}; available: {', '.join(PRIMARY)}"
        )
    return name


def resolve_second(name: str, kind: str, is_complex: bool) -> str:
    """The second solver's name for this problem (``auto`` -> the table's choice)."""
    fits = [s for s, handles in SECOND.items() if (kind, is_complex) in handles]
    if name == "auto":
        return fits[0]
    if name not in SECOND:
        raise InvalidParameter(
            f"unknown second solver {name!r}; available: auto, {', '.join(SECOND)}"
        )
    if name not in fits:
        what = f"{'complex' if is_complex else 'real'} {kind.upper()}"
        raise InvalidParameter(
            f"second solver {name!r} cannot solve {what}; use one of: {', '.join(fits)}"
        )
    return name


#: ``optimal``: the solver met its tolerances; ``inaccurate``: it returned a point
#: but only met its reduced tolerances (Clarabel 'AlmostSolved', OSQP 'solved
#: inaccurate'); the certificate then decides. The others carry no solution.
OUTCOME_STATUSES = ("optimal", "inaccurate", "infeasible", "failed", "timeout")

_COUNTS: Counter[str] = Counter()


@dataclass(frozen=True, eq=False)
class SolveOutcome:
    """One solver call on the conditioned (scaled, compressed) problem.

    ``x`` and ``dual`` are in the conditioned variables; ``dual`` is the multiplier
    ``w`` of the equality constraints with the sign convention
    ``A^* w in d||x||_1`` (BP only, None when the backend does not give it).
    ``seconds`` is the whole call; ``setup_seconds`` the part spent building the
    solver's data (CVXPY canonicalization, the KKT matrix assembly).
    """

    solver: str
    version: str
    status: str
    x: np.ndarray | None = None
    dual: np.ndarray | None = None
    seconds: float = float("nan")
    setup_seconds: float = float("nan")
    iterations: int = -1
    message: str = ""

    def __post_init__(self) -> None:
        if self.status not in OUTCOME_STATUSES:
            raise ValueError(f"unknown outcome status {self.status!r}")

    @property
    def found(self) -> bool:
        return self.status in ("optimal", "inaccurate") and self.x is not None


def count_solve(backend: str) -> None:
    """Record one call of ``backend`` (called by every backend before it solves)."""
    _COUNTS[backend] += 1


def solve_counts() -> dict[str, int]:
    """Solver calls made in this process so far, by backend name."""
    return dict(_COUNTS)


def version_of(dist: str) -> str:
    """Installed version of a distribution, or ``'missing'``."""
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "missing"


@cache
def versions() -> dict[str, str]:
    """Versions of every library a truth depends on (part of the cache key)."""
    return {d: version_of(d) for d in ("numpy", "scipy", "cvxpy", "clarabel", "osqp",
                                       "scikit-learn", "spgl1")}
