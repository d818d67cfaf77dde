"""The BP certificate of largest margin: the dual w that leaves the most room off the support.

For a support S with phases ``s = sign(x_S)``, every w with ``A_S^* w = s`` and
``||A^* w||_inf <= 1`` proves that x is a BP solution (:mod:`.bp_certificate`), and one
with ``max_{i not in S} |(A^* w)_i| < 1`` (with ``A_S`` injective) that it is the only
one. The least-squares (Fuchs) w is tried first; where its off-support maximum reaches
1, the w that minimizes that maximum can still stay below it. :func:`lp_certificate`
finds that w, the last resort of :func:`~.bp_certificate.heuristic_optimality_check`.
"""

from __future__ import annotations

import numpy as np

from ..errors import SolverError
from ..linalg import largest_margin_dual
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

    .. math::

        t^* = \\min_w \\; \\|A_{S^c}^* w\\|_\\infty
        \\quad \\text{s.t.} \\quad A_S^* w = \\operatorname{sign}(x_S).

    ``t* < 1`` with ``A_S`` injective proves that the x with that support and signs is
    the *unique* BP solution; ``t* <= 1`` proves optimality. The least-squares (Fuchs)
    w is feasible here but not optimal: on the paper's array-imaging matrix it gives
    ``max |A^* w| ~ 1.02-1.11`` where ``t* ~ 0.96-0.99``. The program is
    :func:`benchharness.linalg.largest_margin_dual` (an LP by HiGHS for real data, an
    SOCP by Clarabel for complex), over ``w = w0 + N z`` with ``w0`` the least-squares
    solution and ``N`` a basis of ``null(A_S^*)`` from one SVD of ``A_S``; the w it
    returns is re-checked by :func:`check_bp`, never trusted.

    For a numerically rank-deficient A, w is searched in the range of ``U_r``
    (``basis``): outside it ``A^* w`` barely moves, which only makes the program
    ill-posed. ``signs`` are the phases ``sign(x_S)`` for complex x.
    """
    settings = settings or TruthSettings()
    n = A.shape[1]
    off = np.setdiff1d(np.arange(n), support)
    if off.size == 0:
        return None
    At = A if basis is None else basis.conj().T @ A
    gamma = float(np.max(np.linalg.norm(At, axis=0)))  # scale to O(1); w maps back exactly
    At = At / gamma
    U, sv, Vh = np.linalg.svd(At[:, support], full_matrices=True)
    k = int(np.count_nonzero(sv > 1e-12 * sv[0])) if sv.size and sv[0] > 0 else 0
    # w0 = A_S^{+*} s: the least-squares solution of A_S^* w = s in the range of A_S
    w0 = U[:, :k] @ ((Vh[:k] @ signs) / sv[:k])
    try:
        w = largest_margin_dual(At[:, off], w0, U[:, k:], time_limit=settings.time_limit)
    except SolverError:
        return None
    w = w / gamma
    return w if basis is None else basis @ w
