"""The LP dual certificate: the best w for a given support and sign pattern.

.. math::

    t^* = \\min_w \\; \\|A_{S^c}^* w\\|_\\infty
    \\quad \\text{s.t.} \\quad A_S^* w = \\operatorname{sign}(x_S).

``t* < 1`` with ``A_S`` injective proves that the x with that support and signs is the
*unique* BP solution; ``t* <= 1`` proves optimality. The least-squares (Fuchs) choice
``w = A_S (A_S^* A_S)^{-1} sign(x_S)`` is feasible for this program but not optimal:
on the paper's array-imaging matrix it gives ``max |A^* w| ~ 1.02-1.11`` where
``t* ~ 0.96-0.99`` (measured in prototypes). An LP (real) or SOCP (complex) solved by
CVXPY + Clarabel -- and the w it returns is re-checked in numpy by
:mod:`.certificate`, never trusted.

For a numerically rank-deficient A, w is searched in the range of ``U_r`` (``basis``):
outside it ``A^* w`` barely moves, which only makes the program ill-posed.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

from . import cvxpy_
from .settings import TruthSettings

__all__ = ["lp_certificate"]


def lp_certificate(
    A: np.ndarray,
    support: np.ndarray,
    signs: np.ndarray,
    *,
    basis: np.ndarray | None = None,
    settings: TruthSettings | None = None,
) -> np.ndarray | None:
    """The w minimizing ``||A_{S^c}^* w||_inf`` subject to ``A_S^* w = signs``; None on failure.

    Parameters
    ----------
    A : ndarray (m x n)
        The original matrix.
    support, signs : ndarray
        S and ``sign(x_S)`` (phases for complex x).
    basis : ndarray (m x r), optional
        Orthonormal basis of the numerical range; w is restricted to it.
    """
    settings = settings or TruthSettings()
    n = A.shape[1]
    off = np.setdiff1d(np.arange(n), support)
    if off.size == 0:
        return None
    B = basis
    At = A if B is None else B.conj().T @ A
    gamma = float(np.max(np.linalg.norm(At, axis=0)))  # scale to O(1); w maps back exactly
    At = At / gamma
    cplx = bool(np.iscomplexobj(At) or np.iscomplexobj(signs))
    v = cp.Variable(At.shape[0], complex=cplx)
    AH = At.conj().T
    prob = cp.Problem(cp.Minimize(cp.norm_inf(AH[off] @ v)), [AH[support] @ v == signs])
    outcome = cvxpy_.run(prob, settings)
    if outcome.status not in ("optimal", "inaccurate") or v.value is None:
        return None
    w = np.asarray(v.value) / gamma
    return w if B is None else B @ w
