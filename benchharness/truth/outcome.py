"""``SolveOutcome``: what one solver call returned, in a vendor-neutral form.

Every backend (CVXPY + Clarabel, Clarabel direct, HiGHS, OSQP) maps its vendor
status onto the small set ``OUTCOME_STATUSES`` and counts its calls, so a test can
prove that a cached truth did no solve (:func:`solve_counts`).
"""

from __future__ import annotations

import importlib.metadata
from collections import Counter
from dataclasses import dataclass
from functools import cache

import numpy as np

__all__ = [
    "OUTCOME_STATUSES",
    "SolveOutcome",
    "count_solve",
    "solve_counts",
    "versions",
    "version_of",
]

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
                                       "scikit-learn")}
