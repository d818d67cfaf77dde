"""Tolerances and solver settings of the truth module: one table, one place.

Three kinds of tolerance are kept apart, because they answer different questions:

* ``tol`` -- how hard each *solver* is asked to work (Clarabel's gap and feasibility
  tolerances, HiGHS's feasibility tolerances, OSQP's ``eps``). It decides how close the
  raw solver output is to the optimum; it decides nothing about the status.
* ``CERT_TOL`` -- what the *optimality certificate* accepts (the Lorenz-Pfetsch-Tillmann
  heuristic optimality check, the LASSO KKT check): relative residuals up to 1e-6.
* ``AGREE_RTOL`` -- how far the *two solvers'* raw answers may be apart before the
  status is ``disagreement``.

Measured (``benchmarks/bench_truth.py`` and the tests): with ``tol=1e-10`` Clarabel's
raw x is 1e-7 to 1e-11 from the exact solution (relative, l2); OSQP with polishing
lands on the exact active-set solution (KKT 1e-14) or 1e-8 away when polishing
fails; HiGHS's simplex vertex is 1e-12 away. The certified truth is then refined on
its support (least squares) to 1e-13 or better, so the returned x does not inherit
the solvers' 1e-8.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from ..errors import InvalidParameter

__all__ = [
    "DEFAULT_TOL",
    "DEFAULT_TIME_LIMIT",
    "CERT_TOL",
    "AGREE_RTOL",
    "AGREE_RTOL_COMPLEX",
    "UNIQUE_MARGIN",
    "DENSE_LIMIT",
    "MAX_BLOCK_ENTRIES",
    "MAX_GRAM_ENTRIES",
    "TruthSettings",
]

#: Solver tolerance requested by default (relative; Clarabel gap and feasibility).
DEFAULT_TOL = 1e-10

#: Wall-clock limit in seconds for *each* solver call (primary and second separately).
DEFAULT_TIME_LIMIT = 600.0

#: Acceptance threshold of the optimality certificate (relative residuals, duality gap).
CERT_TOL = 1e-6

#: The second solver confirms a truth x when
#: ``||x - x2|| / max(||x||, ||x2||, ||y|| / ||A||_2) <= AGREE_RTOL`` (real data).
AGREE_RTOL = 1e-6

#: The same for complex data. Interior-point solutions on second-order cones approach
#: the zero entries like the square root of the barrier parameter: measured on complex
#: LASSO (30 x 90), Clarabel's x is 2e-5 to 2e-4 from the exact solution at tol 1e-8,
#: 5e-6 to 1e-5 at 1e-10, 6e-8 to 7e-7 at 1e-12 (then 'AlmostSolved'). The certificate
#: still proves the refined x to 1e-15; the second solver's role here is to rule out a
#: gross error, which 1e-4 does.
AGREE_RTOL_COMPLEX = 1e-4

#: A dual certificate proves uniqueness when its largest off-support entry is at most
#: ``1 - UNIQUE_MARGIN`` (BP: ``|(A^* w)_i|``; LASSO: ``|(A^*(y - Ax))_i| / tau``).
UNIQUE_MARGIN = 1e-9

#: A LinearOperator A is densified for the solvers when ``m * n`` is at most this
#: (4e6 entries: 64 MB complex); a larger operator gets status ``solver_failed``.
#: Interior-point cost grows like ``n m^2``: larger dense problems are out of reach anyway.
DENSE_LIMIT = 4_000_000

#: The largest dense block of columns the truth builds from A (a working set ``A_W``,
#: a candidate support ``A_S`` of an operator): 4e7 entries, 320 MB real. Beyond it the
#: status says so (column generation, working sets) or the candidate is skipped
#: (certificate): an operator with m = 10^5 rows would otherwise be asked for m columns.
MAX_BLOCK_ENTRIES = 40_000_000

#: The largest working set compressed through a closed-form Gram matrix
#: (:mod:`.compression`), in entries of ``G = A_W^* A_W`` (|W|^2): 1.6e7, |W| = 4000,
#: 128 MB real. The restricted interior point factors a dense block of that order, so
#: a larger one would not finish in a truth's time anyway; the status then names |W|.
MAX_GRAM_ENTRIES = 16_000_000


@dataclass(frozen=True)
class TruthSettings:
    """What a truth computation was asked to do; part of the cache key.

    ``time_limit`` is deliberately not in :meth:`key`: it changes whether a solve
    finishes, not what a finished solve returns (timeouts are never cached).
    ``working_set``: LASSO's working sets (:mod:`.working_set`); for BP, column
    generation (``method="cg"``, :mod:`.column_generation`) rather than all columns.
    ``linear_solver`` is Clarabel's KKT factorization (see :meth:`clarabel_options`).
    """

    solver: str = "clarabel"
    second_solver: str = "auto"
    tol: float = DEFAULT_TOL
    time_limit: float = DEFAULT_TIME_LIMIT
    cert_tol: float = CERT_TOL
    agree_rtol: float = AGREE_RTOL
    working_set: bool = True
    linear_solver: str = "qdldl"

    @classmethod
    def for_data(cls, *, is_complex: bool, **kwargs: Any) -> TruthSettings:
        """Settings with the agreement tolerance and KKT solver that fit real or complex data."""
        kwargs.setdefault("agree_rtol", AGREE_RTOL_COMPLEX if is_complex else AGREE_RTOL)
        kwargs.setdefault("linear_solver", "faer" if is_complex else "qdldl")
        return cls(**kwargs)

    def __post_init__(self) -> None:
        for name in ("tol", "time_limit", "cert_tol", "agree_rtol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InvalidParameter(f"{name} must be a finite number > 0, got {v!r}")
        if self.linear_solver not in ("qdldl", "faer"):
            raise InvalidParameter(
                f"linear_solver must be 'qdldl' or 'faer', got {self.linear_solver!r}")

    def key(self) -> dict[str, Any]:
        d = asdict(self)
        d.pop("time_limit")
        return d

    def clarabel_options(self) -> dict[str, Any]:
        """Clarabel settings for ``tol``.

        The KKT-ratio tolerance is kept 100x looser than the gap: at 1e-10 on both,
        Clarabel stalls at the last step ('AlmostSolved') on dense 500 x 2000 data.
        The KKT factorization (``linear_solver``, chosen by :meth:`for_data`) runs on
        one thread: deterministic round-off whatever the core count, no
        oversubscription when the runner solves cells in parallel, and on the loaded
        2-core test machine faer's two threads were slower than one (imaging LASSO:
        18.9 s vs 11.2 s). Measured:

        * complex data (real-embedded SOCPs, 63 x 840 to 126 x 1681): QDLDL ended
          'AlmostSolved' 2e-6 to 7e-6 from the solution where faer reached 5e-11 to
          1e-9 'Solved', at equal speed -- faer;
        * real data (BP 500 x 2000): the same iterations and accuracy (1.8e-9), 9 s
          of CPU with QDLDL against 17 s with faer -- QDLDL.
        """
        return {
            "direct_solve_method": self.linear_solver,
            "max_threads": 1,
            "tol_gap_abs": self.tol,
            "tol_gap_rel": self.tol,
            "tol_feas": self.tol,
            "tol_ktratio": min(1e-6, 100 * self.tol),
            "max_iter": 400,
            "time_limit": float(self.time_limit),
        }
