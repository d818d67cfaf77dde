"""The restricted BP with one feasible point, solved in closed form.

When ``B`` (the range form of :mod:`.bp_restricted`) is square and invertible -- W of
full column rank, |W| < m, y in its range -- ``x = B^{-1} c`` is the only feasible point
and so the solution, and a restricted dual is any ``w = basis B^{-*} g`` with g a
subgradient of ``||x||_1`` (every such w is optimal: ``Re(c^* v) = Re(x^* B^* v) =
||x||_1``). g is the least-norm (Fuchs) choice on the support, clipped to the unit box
off it: the dual that prices fewest columns in.

A drawn partial DCT (2e4 x 1e5, k = 1000) reaches y with |W| of a few thousand
columns; an interior-point solve of that dense square system is what made the loop too
slow, and it has nothing to optimize.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla

from ..linalg import rcond_triangular
from .bp_restricted import SINGULAR_RCOND, Restricted
from .refine import sign
from .solvers import SolveOutcome

__all__ = ["ONE_POINT_FROM", "solve_one_point"]

#: A restricted problem with one feasible point and at least this many columns is
#: solved in closed form (:func:`solve_one_point`); smaller ones go to CVXPY + Clarabel
#: like every other, which costs them a second at most.
ONE_POINT_FROM = 1024


def solve_one_point(sys: Restricted) -> tuple[SolveOutcome, np.ndarray] | None:
    """(outcome on W, w) for a restricted problem with one feasible point (the module
    docstring); None when ``B`` is not square and invertible, or has fewer than
    ``ONE_POINT_FROM`` columns."""
    B, c = sys.B, sys.c
    if sys.form != "range" or B is None or c is None:
        return None
    k = B.shape[1]
    if k < ONE_POINT_FROM or B.shape[0] != k or sys.rank != k:
        return None
    t0 = time.perf_counter()
    if sys.upper and rcond_triangular(B) <= SINGULAR_RCOND:
        return None
    x = sla.solve_triangular(B, c) if sys.upper else np.linalg.solve(B, c)
    g = _fuchs_subgradient(B, c, x)
    v = (sla.solve_triangular(B, g, trans="C") if sys.upper
         else np.linalg.solve(B.conj().T, g))
    w = sys.dual(v)
    out = SolveOutcome(solver="closed_form", version="", status="optimal", x=x, dual=w,
                       seconds=time.perf_counter() - t0, setup_seconds=0.0, iterations=0,
                       message="the restricted problem's one feasible point, x = B^{-1} c")
    return out, w


def _fuchs_subgradient(B: np.ndarray, c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """A subgradient g of ``||x||_1``: ``sign(x)`` on the support S, and off it
    ``B^* v_f`` (``v_f`` the least-norm v with ``B_S^* v = sign(x_S)``) clipped to the
    unit box."""
    a = np.abs(x)
    S = np.flatnonzero(a > 1e-9 * a.max()) if a.size and a.max() > 0 else np.zeros(0, int)
    g = np.zeros(B.shape[1], dtype=np.result_type(B, c, float))
    if S.size:
        s = sign(x[S])
        BS = B[:, S]
        v_f = BS @ np.linalg.solve(BS.conj().T @ BS, s)
        g = B.conj().T @ v_f
        big = np.abs(g) > 1.0
        big[S] = False
        g[big] /= np.abs(g[big])
        g[S] = s
    return g
