"""Working sets for LASSO: solve on a few columns, then prove optimality on all of them.

The interior-point cost of the LASSO grows like ``n m^2`` with the number of columns n,
while the solution lives on a support S that is small for all but the smallest tau.
A minimizer of the LASSO restricted to the columns W (zero elsewhere) is a minimizer of
the full LASSO exactly when the KKT condition also holds off W,

.. math::

    |a_j^* (y - A x)| \\le \\tau \\qquad (j \\notin W),

the criterion of working-set and screening methods (glmnet's strong rules, celer,
skglm). So: solve on W; while some column off W violates it (beyond ``KKT_TOL``), add
the columns with ``|a_j^*(y - A x)| > (1 - NEAR) tau`` -- the *nearly* active ones too,
the most violating first and at most ``max(INITIAL_SIZE, |W|)`` per round -- and
repeat: the pricing rule of the one restricted-solve loop
(:mod:`.restricted`), which ends because W grows strictly, at worst to all n columns. (Stopping
only when no column is *nearly* active, as before, grew W to 4881 of 65536 columns on
a noisy partial DCT, m = 64, whose neighbouring columns are nearly parallel.)

W starts as the ``INITIAL_SIZE`` columns most correlated with y; the taus are taken
from the largest down (the support grows as tau shrinks), each starting from the W the
previous one ended with. Each W is one :class:`~.lasso_program.LassoProgram`, so
canonicalize-once (DPP) holds for every tau that does not grow W.

None of this is trusted: the truth module certifies the final x on the original A
with all its columns (:mod:`.lasso_certificate`), exactly as without a working set.

Why: on the imaging LASSO (100 x 1681, beta = 0.05) over 16 tau the final sets hold 64
to 248 of the 1681 columns, and the solves on them cost less than a tenth of those on all
columns (``benchmarks/bench_truth.py`` measures it; docs/truth.md gives the figures).
BP's counterpart is :mod:`.column_generation`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..linalg import Matrix, matvec, rmatvec
from . import restricted
from .compression import Block, Columns, block_of
from .lasso_program import LassoProgram
from .restricted import INITIAL_SIZE, Step, compress_rows
from .settings import TruthSettings

__all__ = ["NEAR", "KKT_TOL", "INITIAL_SIZE", "LassoPricing", "WorkingSetRun", "solve_lasso"]

#: Columns with ``|a_j^*(y - A x)| > (1 - NEAR) tau`` join the working set.
NEAR = 1e-3

#: The loop ends when no column off W has ``|a_j^*(y - A x)| > (1 + KKT_TOL) tau``
#: (the interior point's accuracy; the certificate then checks all columns exactly).
KKT_TOL = 1e-7


class LassoPricing:
    """LASSO's pricing rule at ``tau`` (set before each loop; the rule outlives it).

    One :class:`~.lasso_program.LassoProgram` per working set, on its compressed rows:
    a tau that does not grow W re-solves the program of the tau before (DPP).
    """

    def __init__(self, A: Matrix, y: np.ndarray, settings: TruthSettings, *,
                 initial_size: int = INITIAL_SIZE) -> None:
        self.A, self.y, self.settings = A, y, settings
        self.initial_size = initial_size
        self.tau = float("nan")
        self.programs = 0
        self._W: np.ndarray | None = None
        self._program: LassoProgram | None = None

    def program(self, W: np.ndarray, AW: Block) -> LassoProgram:
        if self._program is None or self._W is None or not np.array_equal(W, self._W):
            rows = compress_rows(AW, self.y)
            self._program = LassoProgram(rows.B, rows.c)
            self._W = W.copy()
            self.programs += 1
        return self._program

    def step(self, W: np.ndarray, AW: Block) -> Step:
        out = self.program(W, AW).solve(self.tau, self.settings)
        if not out.found:
            return Step(out)
        assert out.x is not None
        x = np.zeros(self.A.shape[1], dtype=out.x.dtype)
        x[W] = out.x
        v = np.abs(rmatvec(self.A, self.y - matvec(self.A, x))) / self.tau
        v[W] = 0.0
        if not np.any(v > 1.0 + KKT_TOL):
            return Step(out)
        # the nearly active ones too, the most violating first
        return Step(out, scores=v - (1.0 - NEAR), count=max(self.initial_size, W.size))


@dataclass(frozen=True, eq=False)
class WorkingSetRun(restricted.EndView):
    """The primary's outcome at one tau on the full column space, and how it was reached.

    ``outcome.x`` has all n entries (zero off ``columns``); ``outcome.seconds`` and
    ``outcome.iterations`` add up every restricted solve for this tau; ``programs`` is
    the number of programs built for it.
    """

    end: restricted.LoopEnd
    programs: int


def solve_lasso(
    A: Matrix,
    y: np.ndarray,
    taus: np.ndarray,
    settings: TruthSettings,
    *,
    initial_size: int = INITIAL_SIZE,
) -> list[WorkingSetRun]:
    """The LASSO at each tau by the working-set loop; results in the order of ``taus``.

    The taus are solved from the largest down, each from the W the previous one ended
    with. A failed restricted solve (timeout, numerical failure) ends that tau with its
    status. A may be a LinearOperator: its columns are then A applied to unit vectors
    (or its closed-form columns; a large W of an operator with a closed-form Gram is
    compressed through the Gram, :mod:`.compression`), and the KKT check off W is one
    adjoint, as for a dense A.
    """
    n = A.shape[1]
    corr = np.abs(rmatvec(A, y))
    W = np.sort(np.argsort(-corr, kind="stable")[: min(n, initial_size)])
    rule = LassoPricing(A, y, settings, initial_size=initial_size)
    source = Columns(A)
    dtype = np.result_type(A.dtype, y, float)
    block = block_of(source, W, y.size, dtype)
    results: dict[int, WorkingSetRun] = {}
    for i in np.argsort(-np.asarray(taus), kind="stable"):
        rule.tau = float(taus[i])
        before = rule.programs
        end = restricted.solve_on_working_sets(
            rule, source, y.size, n, W, block=block, dtype=dtype, what="working set")
        W, block = end.columns, end.block
        results[i] = WorkingSetRun(end, rule.programs - before)
    return [results[i] for i in range(len(taus))]
