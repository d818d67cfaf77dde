"""ADMM on the dual of basis pursuit, as in YALL1 (Yang and Zhang 2011), batched over tau."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import InvalidParameter
from ..problem import Problem
from ..vocabulary import Objective
from .batch import DEFAULT_MAX_ITER, DEFAULT_TOL, TauBatch
from .norms import relative_norms
from .references import References
from .steps import lipschitz
from .trace import Trace

__all__ = ["admm_bp"]

#: Singular values of the Gram matrix ``A A^*`` below this fraction of the largest are
#: treated as zero by the exact dual step (the imaging matrix is rank deficient).
GRAM_RTOL = 1e-12


def _box(U: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Projection of each column of U onto ``{w : |w_i| <= radius_j}`` (modulus, complex too)."""
    mod = np.abs(U)
    outside = mod > radius
    scale = np.ones_like(mod)
    np.divide(np.broadcast_to(radius, mod.shape), mod, out=scale, where=outside)
    return U * scale


def _gram_pinv(problem: Problem) -> np.ndarray:
    """The pseudo-inverse of ``A A^*`` (m x m), from 2m products once (m by A^*, m by A)."""
    AAh = problem.matvec(problem.rmatvec(np.eye(problem.m, dtype=problem.dtype)))
    AAh = 0.5 * (AAh + AAh.conj().T)
    vals, vecs = np.linalg.eigh(AAh)
    keep = vals > GRAM_RTOL * vals[-1]
    return (vecs[:, keep] / vals[keep]) @ vecs[:, keep].conj().T


def admm_bp(
    problem: Problem,
    taus: Any,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: References | Mapping[str, Any] | None = None,
    beta: float = 1.0,
    gamma: float = 1.0,
    dual_step: str = "auto",
) -> list[Trace]:
    """ADMM for basis pursuit on its dual, YALL1's primal-dual scheme [1]_.

    Parameters
    ----------
    problem : Problem
        Dense or LinearOperator A, real or complex.
    taus : array_like of shape (k,)
        Radii of the dual box (below), run together as k columns.
    max_iter, tol, references
        As for every method; the practical stop needs the change of x and of the dual
        variable z below ``tol``.
    beta : float
        The penalty in units of ``1 / ||A||^2`` (``beta_abs = beta / ||A||^2``).
    gamma : float
        The multiplier's step; with the exact dual step ADMM converges for
        ``0 < gamma < (1 + sqrt 5) / 2`` [1]_; for the linearized step keep ``gamma <= 1``.
    dual_step : {"auto", "exact", "linearized"}
        ``exact``: the z-minimization solved with the pseudo-inverse of ``A A^*`` (2m
        products once, dense or operator); ``linearized``: one gradient step of
        length ``1 / (beta_abs ||A||^2)`` (exact when ``A A^* = I``, as for the partial
        DCT); ``auto``: exact for dense A, linearized for operators.

    Returns
    -------
    list of Trace
        One per tau; the history's objective is ``||x_k||_1``; ``Trace.dual`` is z.

    Notes
    -----
    Basis pursuit ``min ||x||_1 s.t. A x = y`` has the dual
    ``max Re<y, z> s.t. ||A^* z||_inf <= tau`` (scaled by tau: ``z = tau z_1``, ``z_1``
    the dual of radius 1), that is ``min_{z,w} -Re<y, z> + indicator_{|w_i| <= tau}(w)``
    s.t. ``A^* z = w``. ADMM on its augmented Lagrangian, with the primal x as the
    multiplier of ``A^* z = w`` and ``beta_abs`` the penalty ([1]_, the ADM on the dual):

    .. math::

        w_{k+1} = P_{\\tau}(A^* z_k + x_k / \\beta), \\quad
        z_{k+1} = (A A^*)^{+} \\big(A w_{k+1} - (A x_k - y)/\\beta\\big), \\quad
        x_{k+1} = x_k + \\gamma \\beta (A^* z_{k+1} - w_{k+1}),

    :math:`P_\\tau` the projection on the box (on the modulus for complex data). At a
    fixed point ``A x = y`` and ``A^* z = w`` with x in the normal cone of the box at w:
    ``A^* z in tau d||x||_1``, the optimality of x for BP. **What tau means**: the
    dual's scale; the limit is x_bp for every tau, and tau (relative to
    ``||x|| ||A||^2``) sets how the iterations split their work between the primal and
    the dual, as alpha does for GeLMA: with ``tau = alpha ||A^* y||_inf`` and
    ``beta_abs = beta / ||A||^2`` the iteration is invariant under ``A, y -> cA, cy``.
    Three products per iteration: ``A w``, ``A^* z`` and ``A x`` (the residual).

    References
    ----------
    .. [1] J. Yang, Y. Zhang, "Alternating direction algorithms for l1-problems in
       compressive sensing", SIAM J. Sci. Comput. 33 (2011).
    """
    for name, value in (("beta", beta), ("gamma", gamma)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise InvalidParameter(f"{name} must be a positive number, got {value!r}")
    if gamma >= (1 + 5**0.5) / 2:
        raise InvalidParameter(f"gamma must be below (1 + sqrt 5) / 2, got {gamma!r}")
    if dual_step not in ("auto", "exact", "linearized"):
        raise InvalidParameter(
            f"dual_step must be 'auto', 'exact' or 'linearized', got {dual_step!r}")
    exact = dual_step == "exact" or (dual_step == "auto" and not problem.is_operator)
    L = lipschitz(problem)
    b = float(beta) / L
    batch = TauBatch(problem, taus, algorithm="admm_bp", objective="l1", max_iter=max_iter,
                     tol=tol, references=references,
                     info={"beta": b, "gamma": gamma,
                           "dual_step": "exact" if exact else "linearized"})
    gram_pinv = _gram_pinv(batch.problem) if exact else None  # shared by the columns
    s = batch.live(X=batch.zeros(problem.n), Z=batch.zeros(problem.m),
                   AhZ=batch.zeros(problem.n), radius=batch.tau[None, :],
                   z_change=np.zeros(batch.k))
    # the dual iterate z is the dual estimate itself (GeLMA's is z + r)
    for R in batch.steps(s, dual=lambda s, R: s.Z - R, extra_change=lambda s: s.z_change):
        W = _box(s.AhZ + s.X / b, s.radius)
        if gram_pinv is not None:
            Z = gram_pinv @ (batch.matvec(W) + R / b)  # (A x - y) / beta = -R / beta
        else:  # one gradient step on the z-subproblem, length 1 / (b L)
            Z = s.Z - (b * batch.matvec(s.AhZ - W) - R) / (b * L)
        s.z_change = relative_norms(Z - s.Z, Z)
        s.Z = Z
        s.AhZ = batch.rmatvec(Z)
        s.X = s.X + (gamma * b) * (s.AhZ - W)
    return batch.traces()


admm_bp.solves = Objective.BP  # type: ignore[attr-defined]
