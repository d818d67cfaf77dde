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
repeat; the loop ends because W grows strictly, at worst to all n columns. (Stopping
only when no column is *nearly* active, as before, grew W to 4881 of 65536 columns on
a noisy partial DCT, m = 64, whose neighbouring columns are nearly parallel.)

W starts as the ``INITIAL_SIZE`` columns most correlated with y; the taus are taken
from the largest down (the support grows as tau shrinks), each starting from the W the
previous one ended with. Each W is one :class:`~.lasso_program.LassoProgram`, so
canonicalize-once (DPP) holds for every tau that does not grow W.

None of this is trusted: the truth module certifies the final x on the original A
with all its columns (:mod:`.lasso_certificate`), exactly as without a working set.

Measured (``benchmarks/bench_truth.py``; loaded 2-core machine): the imaging LASSO
(100 x 1681, beta = 0.05) over 16 tau took 21.5 s with working sets (final sets of 64
to 248 columns), against about 300 s on all columns. BP's counterpart is
:mod:`.column_generation`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from ..linalg import Matrix, columns, matvec, rmatvec
from .column_generation import MAX_ENTRIES
from .lasso_program import LassoProgram
from .settings import TruthSettings
from .solvers import SolveOutcome

__all__ = ["NEAR", "KKT_TOL", "INITIAL_SIZE", "WorkingSetRun", "compress_rows", "solve_lasso"]

#: Columns with ``|a_j^*(y - A x)| > (1 - NEAR) tau`` join the working set.
NEAR = 1e-3

#: The loop ends when no column off W has ``|a_j^*(y - A x)| > (1 + KKT_TOL) tau``
#: (the interior point's accuracy; the certificate then checks all columns exactly).
KKT_TOL = 1e-7

#: Size of the first working set: the columns most correlated with y.
INITIAL_SIZE = 64


def compress_rows(A_W: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(R, Q^* y)`` from the thin QR ``A_W = Q R`` when A_W has more rows than columns.

    ``||A_W x - y||^2 = ||R x - Q^* y||^2 + ||y - Q Q^* y||^2``: the same minimizers in x,
    with |W| rows instead of m. Without it a restricted solve at m = 10^5 carries a
    residual variable of 10^5 entries and took longer than the solution needs columns.
    """
    m, w = A_W.shape
    if m <= w:
        return A_W, y
    Q, R = np.linalg.qr(A_W)
    return R, Q.conj().T @ y


@dataclass(frozen=True, eq=False)
class WorkingSetRun:
    """The primary's outcome at one tau on the full column space, and how it was reached.

    ``outcome.x`` has all n entries (zero off ``columns``); ``outcome.seconds`` and
    ``outcome.iterations`` add up every restricted solve for this tau.
    """

    outcome: SolveOutcome
    columns: np.ndarray
    rounds: int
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

    A failed restricted solve (timeout, numerical failure) ends that tau with its status.
    A may be a LinearOperator: its columns are then A applied to unit vectors, and the
    KKT check off W is one adjoint, as for a dense A.
    """
    n = A.shape[1]
    corr = np.abs(rmatvec(A, y))
    W = np.sort(np.argsort(-corr, kind="stable")[: min(n, initial_size)])
    prog = LassoProgram(*compress_rows(columns(A, W), y))
    programs = 1
    results: dict[int, WorkingSetRun] = {}
    for i in np.argsort(-np.asarray(taus), kind="stable"):
        tau = float(taus[i])
        spent, iters, rounds, setup = 0.0, 0, 0, 0.0
        built_here = 0
        while True:
            rounds += 1
            out = prog.solve(tau, settings)
            spent += out.seconds
            setup += out.setup_seconds
            iters += max(out.iterations, 0)
            if not out.found:
                results[i] = WorkingSetRun(replace(out, seconds=spent, setup_seconds=setup,
                                                   iterations=iters), W, rounds, built_here)
                break
            x = np.zeros(n, dtype=out.x.dtype)  # type: ignore[union-attr]
            x[W] = out.x
            t0 = time.perf_counter()
            v = np.abs(rmatvec(A, y - matvec(A, x))) / tau
            v[W] = 0.0
            grow = np.flatnonzero(v > 1.0 - NEAR)
            spent += time.perf_counter() - t0
            if not np.any(v > 1.0 + KKT_TOL):
                grow = grow[:0]
            # the most violating first, at most max(initial_size, |W|) per round
            grow = grow[np.argsort(-v[grow], kind="stable")][: max(initial_size, W.size)]
            if grow.size == 0:
                msg = f"{out.message}; working set {W.size} of {n} columns, {rounds} round(s)"
                results[i] = WorkingSetRun(replace(out, x=x, seconds=spent, setup_seconds=setup,
                                                   iterations=iters, message=msg),
                                           W, rounds, built_here)
                break
            if y.size * (W.size + grow.size) > MAX_ENTRIES:
                msg = (f"working set would grow past {MAX_ENTRIES:.0e} entries (m = "
                       f"{y.size}, |W| = {W.size} + {grow.size}); no dense restricted solve "
                       "is attempted at that size")
                results[i] = WorkingSetRun(replace(out, status="failed", x=None, seconds=spent,
                                                   setup_seconds=setup, iterations=iters,
                                                   message=msg), W, rounds, built_here)
                break
            W = np.union1d(W, grow)
            t0 = time.perf_counter()
            prog = LassoProgram(*compress_rows(columns(A, W), y))
            spent += time.perf_counter() - t0
            programs += 1
            built_here += 1
    return [results[i] for i in range(len(taus))]

