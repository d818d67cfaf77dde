"""The one tolerance table of the test suite, and the relative distance it is read with.

The tests of every folder but tests/algorithms take their shared tolerances from ``TOL``
(``from ..tolerances import TOL, rel`` in a folder, tests/truth through its conftest;
``from .tolerances import TOL, rel`` at the top level), so a bound is set, and justified,
once. tests/algorithms imports only ``rel`` from here and still writes its own numbers,
as do a few truth tests. Each entry says what it bounds and why that value; a bound that
belongs to one test only (a formatting check, a measured value quoted to k digits) stays
a literal there, with a comment saying so. The certified truth is refined on its
support, so the distances to planted solutions are at round-off (1e-15 measured);
``planted`` asks for 1e-9, far tighter than the 1e-6 a certificate accepts, and still
10^5 above what is reached. The round-off entries are at least 4 times what the tests
measure (eps = 2.2e-16).
"""

from __future__ import annotations

import numpy as np

__all__ = ["TOL", "rel"]

TOL = {
    # ||x_truth - x_planted|| / ||x_planted|| on planted (certified) instances
    "planted": 1e-9,
    # raw primary vs raw second solver, real data (Truth.solver_distance)
    "agree_real": 1e-6,
    # raw primary vs raw second solver, complex data (SOC interior points, see settings)
    "agree_complex": 1e-4,
    # KKT / certificate residuals of a certified truth, recomputed in the test
    "kkt": 1e-12,
    # what the certificate check accepts (the HOC threshold)
    "cert": 1e-6,
    # -- added for the other folders; "kkt" above also bounds a planted instance's stored
    # certificate, recomputed in the test (A_S^* w = s, the LASSO gradient on S over lam)
    #
    # two sides a few roundings apart, no long sum between them (an entry against its
    # closed form, A / ||a_j||, y = b + lam w, an exact zero, a float read back): eps-sized
    "ulp": 1e-15,
    # b = A x_true recomputed by the test as the generator forms it, relative to ||b||:
    # the same product on the same operands (measured 0)
    "data": 1e-15,
    # a product, closed form or column norm against its dense matrix or explicit formula
    # (A x, A^* r, tau = alpha ||A^* y||_inf, a Green's function), at the fast tests'
    # sizes (n <= 1681): the rounding of a short sum, measured <= 2e-15
    "roundoff": 1e-14,
    # a partial-DCT operator instance (n up to 10^6) against the transform the test builds
    # with scipy.fft: an FFT of length n rounds to ~log2(n) eps, the check's sums to
    # ~sqrt(n) eps (measured 0, as long as both call the same scipy routine)
    "roundoff_operator": 1e-12,
    # a sum of n terms taken in another order (the compiled scan's sums of a history row
    # against numpy's pairwise ones): ~sqrt(n) eps typically, n eps at worst, for
    # n <= 10^4 (measured <= 2e-15)
    "sum_order": 1e-12,
    # an iterate after hundreds of iterations whose steps differ by an ulp of a modulus
    # (the compiled complex route against numpy's): round-off carried by a contraction
    # (measured 2.4e-15 after 400 iterations on the imaging matrix)
    "iterated_ulp": 1e-12,
    # a number an instance records in its meta (certificate margin, cond(A_S),
    # max_off |A^* r| = lam (1 - margin)) recomputed from A, y and w: round-off grown by
    # the cancellation in y - A x and by cond(A_S) < 1e3 (measured <= 3e-14)
    "recorded": 1e-12,
    # ||A||_2 from the SVD, the Gram matrix's eigenvalues or a statement, against the
    # exact value: round-off of the top singular value (measured 2e-16)
    "norm": 1e-12,
    # what a Lanczos estimate of ||A||_2 must reach and state where the value is known
    # (an issue's requirement: the partial DCT's norm "equal 1 to 1e-8"; it reaches 2e-16)
    "norm_lanczos": 1e-8,
    # an independent solver run in the test (HiGHS via linprog, CVXPY + Clarabel) at its
    # default tolerances, unrefined, against the planted x or the package's value
    "independent": 1e-6,
    # a number the package computes from a hand-built input against its value worked out
    # by hand (a few operations on short decimals)
    "hand": 1e-12,
}


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """``||a - b|| / ||b||``."""
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))
