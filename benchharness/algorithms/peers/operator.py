"""The only A a peer library sees: a LinearOperator that applies the problem's products.

A peer that takes an operator (spgl1, pylops/pyproximal) is handed
:func:`peer_operator` of the counted view of the problem, which holds nothing but the
view's ``matvec`` and ``rmatvec``: every product it applies goes through the counter,
and there is no matrix inside it to multiply with directly.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import LinearOperator

from ...problem import Problem

__all__ = ["peer_operator", "explicit_matrix"]


def peer_operator(problem: Problem) -> LinearOperator:
    """A scipy LinearOperator applying ``problem.matvec`` / ``problem.rmatvec``."""
    return LinearOperator(problem.shape, matvec=problem.matvec, rmatvec=problem.rmatvec,
                          matmat=problem.matvec, rmatmat=problem.rmatvec,
                          dtype=problem.dtype)


def explicit_matrix(problem: Problem) -> np.ndarray:
    """A as a plain dense array, for libraries that need the entries (scikit-learn, skglm).

    Their products cannot be counted by a wrapper: each adapter charges its own by the
    convention stated in its docstring. An operator problem is materialized (its n
    products are counted by the view).
    """
    original = getattr(problem, "original", problem)
    if original.is_operator:
        return np.asarray(problem.dense())
    return np.asarray(original.A)
