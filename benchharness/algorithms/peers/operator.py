"""The only A a peer library sees: a LinearOperator that applies the problem's products.

A peer that takes an operator (spgl1, pylops/pyproximal) is handed
:func:`peer_operator` of the counted view of the problem, which holds nothing but the
view's ``matvec`` and ``rmatvec``: every product it applies goes through the counter,
and there is no matrix inside it to multiply with directly. (The peers that need the
entries are written on :func:`benchharness.method`, whose counted A hands them over and
marks the products for the peer to state: :mod:`..measured`.)
"""

from __future__ import annotations

from scipy.sparse.linalg import LinearOperator

from ...problem import Problem

__all__ = ["peer_operator"]


def peer_operator(problem: Problem) -> LinearOperator:
    """A scipy LinearOperator applying ``problem.matvec`` / ``problem.rmatvec``."""
    return LinearOperator(problem.shape, matvec=problem.matvec, rmatvec=problem.rmatvec,
                          matmat=problem.matvec, rmatmat=problem.rmatvec,
                          dtype=problem.dtype)
