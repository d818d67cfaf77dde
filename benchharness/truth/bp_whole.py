"""The whole problem at once: when column generation would grow W to most columns.

On a coherent dictionary (Sparco's ``[DFT, Heaviside]``, ``[DCT, I]``) every restricted
dual prices in a large share of the columns although the solution is sparse (4 and 122
nonzeros): the working set of Sparco 001 grew to 1476 of 2048 columns in 10 rounds,
each solved again from scratch at nearly full size (713 s). When a priced round finds
more columns violating than it may add, so many that W would pass ``WHOLE_SHARE`` of n
(or a W that cannot reach y would grow past it), and the whole problem is wide
(``n >= 2m``), large enough for that to matter and small enough to solve as it is
(``WHOLE_MIN_ENTRIES <= m n <= DENSE_LIMIT``), W takes all n columns at once
(:func:`whole_pays`) and the next solve is the whole problem through
:func:`solve_whole`: Clarabel on BP's dual (m variables), not through CVXPY. Should it
fail, CVXPY + Clarabel solves the same W as any other
(:class:`~.column_generation.BPPricing`).
"""

from __future__ import annotations

import numpy as np

from .settings import DENSE_LIMIT, TruthSettings
from .solvers import SolveOutcome, clarabel_

__all__ = ["WHOLE_SHARE", "WHOLE_MIN_ENTRIES", "whole_pays", "solve_whole"]

#: A round whose joining columns would take W past this share of all n columns sends
#: the loop to the whole problem (:func:`solve_whole`; the module docstring). Measured on
#: Sparco's problems (docs/sparco.md): the coherent 001 and 003 pass it after W = 96 and
#: 749 columns (of 2048; 128 and 512 while Farkas rounds doubled W), the Gaussian-measured
#: 005 and 011 after 112 and 105 (measured with doubling); the others keep their working
#: sets.
WHOLE_SHARE = 0.25

#: ... and only when the whole problem has at least this many entries (``m n``): below
#: it every solve takes a second or less, and column generation through CVXPY stays the
#: route (256 x 1024, Sparco 011, is at the limit: 31 s by column generation, 11 s
#: whole, under load 7-10).
WHOLE_MIN_ENTRIES = 2**18


def whole_pays(size_after: int, m: int, n: int) -> bool:
    """Whether a W about to grow to ``size_after`` of the n columns of an m x n problem
    should take all of them at once (the module docstring)."""
    # n >= 2m: with fewer columns the null-space form of a large W (|W| - m columns)
    # is already smaller than the whole dual (Sparco's square 010 and 903: 8 and 56
    # CPU s whole, 2 and 16 s by column generation)
    return (size_after > WHOLE_SHARE * n and n >= 2 * m
            and WHOLE_MIN_ENTRIES <= m * n <= DENSE_LIMIT)


def solve_whole(A: np.ndarray, y: np.ndarray, settings: TruthSettings) -> SolveOutcome:
    """BP on all columns of ``A`` without CVXPY: Clarabel on BP's dual, whose variables
    are the m entries of w (:func:`.clarabel_.solve_bp_dual`).

    An interior-point solve ends inside the optimal faces, so its w proves a unique
    solution unique (``|a_j^* w| < 1`` off the support); a simplex vertex has m columns
    at ``|a_j^* w| = 1``, which leaves the certificate a largest-margin LP to solve.
    The dual against the primal SOCP, column generation and HiGHS on Sparco's coherent
    problems, measured: docs/sparco.md, "The coherent dictionaries".
    """
    return clarabel_.solve_bp_dual(A, y, settings)
