"""The LASSO homotopy (LARS): the second solver for real basis pursuit and real LASSO.

The LASSO solution ``x(tau)`` of ``min tau ||x||_1 + 1/2 ||A x - y||^2`` is piecewise
linear in tau; on a segment with active set S and signs s,

.. math::

    x_S(\\tau) = (A_S^T A_S)^{-1} (A_S^T y - \\tau s), \\qquad x_{S^c} = 0 ,

and as ``tau -> 0`` it tends to the BP solution (for consistent y the limit is a
minimizer of ``||x||_1`` among the x with ``A x = y``). The homotopy (Osborne,
Presnell and Turlach 2000; Efron et al.'s LARS-lasso) walks the segments from
``tau = ||A^T y||_inf`` down, one column entering or leaving per step -- a pivoting
algorithm unrelated to the interior-point primary, and cheap when the solution is
sparse (one ``A^T`` product and a rank-one Cholesky update per step).

scikit-learn's ``lars_path(method="lasso", alpha_min=0)`` runs it. Two details make it
reach BP exactly:

* sklearn stops when its ``alpha = tau / m`` falls below ``float32`` epsilon
  (1.2e-7) -- relative to ``||A^T y||_inf / m`` that is early for unit-size data.
  The data are scaled by ``c = _REACH * m / ||A^T y||_inf`` first (the path is
  homogeneous in y: ``x_c(c tau) = c x(tau)``), which puts the stop at
  ``tau ~ 1e-16 ||A^T y||_inf``.
* Past the end of the path (y in the range of ``A_S``), sklearn goes on through
  round-off with degenerate drops: measured on 1000 x 5000, beta = 0.01, residual
  2e-11 after 1665 steps; on 40 x 120 a wrong vertex 2e-3 away. So the path is stopped
  at ``alpha_min = _END_RTOL alpha_max``, on the last segment, and finished with the
  segment's own formula at ``tau = 0``, ``x_S = A_S^+ y``, verified
  (:func:`_end_of_path`).

The path needs about 1.7 m steps on noisy data, beyond sklearn's default 500:
``max_iter`` is ``_STEPS_PER_ROW * m + 100``.

For LASSO (:func:`solve_lasso`) the same path is walked once, down to the smallest tau
asked for, and ``x(tau)`` at every tau is read off it by the segment formula (linear
interpolation between the kinks, exact on a piecewise-linear path): one homotopy for
all taus, where OSQP needed one setup and one solve per tau.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import scipy.linalg as sla

from ...linalg import rcond_triangular
from ..settings import TruthSettings
from . import SolveOutcome, count_solve, version_of

__all__ = ["NAME", "solve_bp", "solve_lasso"]

NAME = "lars"

#: ``||A^T (c y)||_inf / m`` after scaling: sklearn's 1.2e-7 stop is then 1.2e-16 of it,
#: below every kink of the path (the end itself is found by :func:`_end_of_path`).
_REACH = 1e9

#: Steps allowed per row of A (entries and drops; measured: 1.7 per row on noisy data).
_STEPS_PER_ROW = 4

#: The path is stopped at ``alpha_min = _END_RTOL alpha_max``, on its last segment:
#: measured on noisy 1000 x 5000, the last kink at 3.6e-7 of alpha_max and the step to
#: the end at 9e-12 (round-off); sklearn interpolates its point at alpha_min exactly.
_END_RTOL = 1e-9

#: The final-segment solve is kept when ``A_S`` is this well conditioned.
_MAX_COND = 1e10


def _end_of_path(A: np.ndarray, y: np.ndarray, coef: np.ndarray) -> np.ndarray | None:
    """The BP end of the path from its point on the last segment, at ``alpha_min``.

    Once y is in the range of ``A_S``, ``x_S(tau) = A_S^+ y - tau (A_S^T A_S)^{-1} s`` and
    the off-support correlations are ``tau`` times constants: no column enters any more,
    and ``x_S(0) = A_S^+ y`` ends the path if no sign changes on the way. Accepted only
    when ``A_S x_S = y`` holds to 1e-10 and the signs are those of the path point
    (entries at round-off, which reach 0 exactly at ``tau = 0``, excepted).
    """
    m = A.shape[0]
    S = np.flatnonzero(coef)
    if not 0 < S.size <= m:
        return None
    Q, R = np.linalg.qr(A[:, S])
    if rcond_triangular(R) <= 1.0 / _MAX_COND:
        return None
    xs = sla.solve_triangular(R, Q.T @ y)
    if np.linalg.norm(A[:, S] @ xs - y) > 1e-10 * float(np.linalg.norm(y)):
        return None
    # An entry whose path coefficient is proportional to tau (a column that entered on
    # the last segment, y already in the range of the others) is 0 at tau = 0: measured
    # 6e-10 at alpha_min, round-off after the solve.
    xs[np.abs(xs) <= 1e-12 * float(np.max(np.abs(xs)))] = 0.0
    keep = xs != 0
    if not np.array_equal(np.sign(xs[keep]), np.sign(coef[S][keep])):
        return None
    x = np.zeros(A.shape[1])
    x[S] = xs
    return x


def solve_bp(A: np.ndarray, y: np.ndarray, settings: TruthSettings) -> SolveOutcome:
    """Real BP as the ``tau -> 0`` end of the LASSO homotopy; x only (no dual).

    ``settings.time_limit`` is not enforced inside sklearn's loop: a path that ran past it
    is reported as ``timeout`` after the fact, without its x.
    """
    if np.iscomplexobj(A) or np.iscomplexobj(y):
        raise TypeError("LARS solves real problems only; complex BP uses the clarabel backend")
    t0 = time.perf_counter()
    m, n = A.shape
    version = version_of("scikit-learn")
    try:
        import sklearn.linear_model  # noqa: F401  (imported here: a missing one is a status)
    except ImportError as exc:  # a dependency of the package; a broken install is a status
        return SolveOutcome(solver=NAME, version=version, status="failed",
                            message=f"lars: scikit-learn cannot be imported ({exc}); "
                                    "pip install 'scikit-learn>=1.3'")
    count_solve(NAME)
    top = float(np.max(np.abs(y @ A))) if y.size else 0.0
    if top == 0.0:
        return SolveOutcome(solver=NAME, version=version, status="optimal", x=np.zeros(n),
                            seconds=time.perf_counter() - t0, setup_seconds=0.0,
                            iterations=0, message="lars: A^T y = 0, x = 0")
    # Columns scaled to unit largest norm (x maps back by the same factors): the path
    # and sklearn's tolerances then see the same numbers whatever the units of A.
    col = float(np.max(np.linalg.norm(A, axis=0)))
    col = col if col > 0 else 1.0
    As = A / col
    top /= col
    c = _REACH * m / top
    max_iter = _STEPS_PER_ROW * m + 100
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            alphas, _, coefs, steps = _bp_path(As, c * y, max_iter)
        except (ValueError, np.linalg.LinAlgError, FloatingPointError) as exc:
            return _no_x(version, "failed", time.perf_counter() - t0, -1, f"lars: {exc}")
    seconds = time.perf_counter() - t0
    degenerate = sum("degenerate" in str(w.message) for w in caught)
    steps = int(steps)
    if seconds > settings.time_limit:
        return _no_x(version, "timeout", seconds, steps,
                     f"lars: time limit {settings.time_limit:g} s exceeded")
    coefs = np.asarray(coefs, dtype=float).ravel()
    if not np.all(np.isfinite(coefs)):
        return _no_x(version, "failed", seconds, steps, "lars: non-finite coefficients")
    msg = f"lars: {steps} steps"
    if degenerate:
        msg += f", {degenerate} degenerate-drop warning(s)"
    if steps >= max_iter:
        return _no_x(version, "failed", seconds, steps, f"{msg}; step limit {max_iter} reached")
    x, end = _bp_of_path(As, y, coefs, c)
    x = x / col
    return SolveOutcome(solver=NAME, version=version, status="optimal", x=x,
                        seconds=time.perf_counter() - t0, setup_seconds=0.0,
                        iterations=steps, message=f"{msg}; {end}")


def _bp_path(As: np.ndarray, cy: np.ndarray, max_iter: int) -> tuple:
    """sklearn's LASSO path of ``(As, cy)`` down to ``alpha_min``, its last point only:
    on a Gram matrix when ``As`` has no more columns than rows, else on ``As``.

    A working set's rows (``|W| <= rank``, the range-compressed ``A_W``) are square: the
    Gram matrix is then no larger than ``As``, and a step's products with it, about
    ``|S| (n - |S|)``, cost less than the two passes over ``As`` of the plain path. A
    drop costs more on it (sklearn swaps Gram rows and columns one position at a time)
    and it holds a second n x n copy for them; on a wide A (the dense BP, n >> m) the
    Gram matrix is the larger and the slower. Measured: docs/truth.md, "Second solver".
    """
    from sklearn.linear_model import lars_path, lars_path_gram
    m, n = As.shape
    path = dict(method="lasso", alpha_min=_END_RTOL * _REACH, max_iter=max_iter,
                return_path=False, return_n_iter=True)
    if n <= m:
        return lars_path_gram(As.T @ cy, As.T @ As, n_samples=m, copy_Gram=False, **path)
    return lars_path(As, cy, **path)


def _no_x(version: str, status: str, seconds: float, steps: int, message: str
          ) -> SolveOutcome:
    """A path that gave no x."""
    return SolveOutcome(solver=NAME, version=version, status=status, seconds=seconds,
                        setup_seconds=0.0, iterations=steps, message=message)


def _bp_of_path(As: np.ndarray, y: np.ndarray, coefs: np.ndarray, c: float
                ) -> tuple[np.ndarray, str]:
    """The BP x of the scaled columns ``As`` from the path's point ``coefs`` at alpha_min
    (of ``c y``), and how it was found: the last segment solved at ``tau = 0``
    (:func:`_end_of_path`), else that point itself."""
    x = _end_of_path(As, y, coefs)
    if x is None:
        return (coefs / c,
                "the last segment does not reach tau = 0 unchanged: its point at alpha_min kept")
    return x, f"last segment (|S| = {np.count_nonzero(x)}) solved at tau = 0"


def solve_lasso(A: np.ndarray, y: np.ndarray, taus: np.ndarray,
                settings: TruthSettings) -> list[SolveOutcome]:
    """Real LASSO at each tau from one homotopy path (``x`` only); in the order of ``taus``.

    The seconds of the one path are charged to the first tau (as OSQP's setup was).
    """
    if np.iscomplexobj(A) or np.iscomplexobj(y):
        raise TypeError("LARS solves real problems only; complex LASSO uses the clarabel backend")
    t0 = time.perf_counter()
    m, n = A.shape
    taus = np.asarray(taus, dtype=float)
    version = version_of("scikit-learn")

    def every(status: str, message: str, seconds: float = 0.0, steps: int = -1
              ) -> list[SolveOutcome]:
        return [SolveOutcome(solver=NAME, version=version, status=status, seconds=seconds,
                             setup_seconds=0.0, iterations=steps, message=message)
                for _ in taus]

    try:
        from sklearn.linear_model import lars_path
    except ImportError as exc:
        return every("failed", f"lars: scikit-learn cannot be imported ({exc}); "
                               "pip install 'scikit-learn>=1.3'")
    count_solve(NAME)
    col = float(np.max(np.linalg.norm(A, axis=0))) if n else 1.0
    col = col if col > 0 else 1.0
    As = A / col
    top = float(np.max(np.abs(y @ As))) if y.size and n else 0.0
    if top == 0.0:
        return [SolveOutcome(solver=NAME, version=version, status="optimal", x=np.zeros(n),
                             seconds=time.perf_counter() - t0, setup_seconds=0.0,
                             iterations=0, message="lars: A^T y = 0, x = 0") for _ in taus]
    # x_c(c tau / col) = c col x(tau): scaled so that sklearn's float32 stop is far below
    c = _REACH * m / top
    alpha_of = c * taus / col / m
    max_iter = _STEPS_PER_ROW * m + 100
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        try:
            alphas, _, coefs, steps = lars_path(
                As, c * y, method="lasso", alpha_min=float(alpha_of.min()), max_iter=max_iter,
                return_path=True, return_n_iter=True)
        except (ValueError, np.linalg.LinAlgError, FloatingPointError) as exc:
            return every("failed", f"lars: {exc}", time.perf_counter() - t0)
    seconds = time.perf_counter() - t0
    if seconds > settings.time_limit:
        return every("timeout", f"lars: time limit {settings.time_limit:g} s exceeded",
                     seconds, int(steps))
    if int(steps) >= max_iter and float(alphas[-1]) > float(alpha_of.min()):
        return every("failed", f"lars: step limit {max_iter} reached before the smallest tau",
                     seconds, int(steps))
    coefs = np.asarray(coefs, dtype=float)
    if not np.all(np.isfinite(coefs)):
        return every("failed", "lars: non-finite coefficients", seconds, int(steps))
    out = []
    for i, a in enumerate(alpha_of):
        x = _on_path(alphas, coefs, float(a)) / (c * col)
        out.append(SolveOutcome(solver=NAME, version=version, status="optimal", x=x,
                                seconds=seconds if i == 0 else 0.0, setup_seconds=0.0,
                                iterations=int(steps),
                                message=f"lars: one path of {int(steps)} steps for "
                                        f"{taus.size} tau"))
    return out


def _on_path(alphas: np.ndarray, coefs: np.ndarray, a: float) -> np.ndarray:
    """The path's point at ``alpha = a``: linear between the kinks that bracket it."""
    if a >= alphas[0]:
        return np.zeros(coefs.shape[0])
    k = int(np.searchsorted(-alphas, -a, side="right")) - 1  # alphas[k] >= a > alphas[k+1]
    if k >= alphas.size - 1:
        return coefs[:, -1].copy()
    lo, hi = alphas[k], alphas[k + 1]
    t = (lo - a) / (lo - hi) if lo != hi else 1.0
    return coefs[:, k] + t * (coefs[:, k + 1] - coefs[:, k])
