"""Support refinement: from a solver's approximate x to the exact solution on its support.

An interior-point x is accurate to 1e-8 or so and has no exact zeros. Once the
support S and the signs are right, the exact solution is a small linear (or, for
complex LASSO, a small nonlinear) system on S, solvable to round-off:

* BP: ``x_S = argmin ||A_S x_S - y||`` (least squares; exact when ``A_S`` is injective
  and y is in its range) -- the recomputation step of the heuristic optimality check
  of Lorenz, Pfetsch and Tillmann [1]_.
* BP, complex, any ``|S|``: complex BP solutions of noisy data have supports between
  m and 2m - 1 (measured: 38 nonzeros for m = 25), where ``A_S`` cannot be injective
  and least squares does not determine x. The optimality system on S,
  ``A_S x_S = y, A_S^* w = x_S / |x_S|``, has as many real equations as unknowns
  (2m + 2|S|) and is solved by Newton's method in ``(x_S, w)`` from the solver's
  primal and dual (least-squares steps: w need not be unique).
* LASSO, real: ``A_S^T (A_S x_S - y) + tau sign(x_S) = 0``, a linear system.
* LASSO, complex: ``F(x_S) = A_S^* (A_S x_S - y) + tau x_S / |x_S| = 0``, solved by
  Newton's method from the solver's x (quadratic convergence from 1e-8).

A refined x is only a *proposal*: :mod:`.bp_certificate` decides whether it is optimal.

References
----------
.. [1] D. A. Lorenz, M. E. Pfetsch, A. M. Tillmann, "Solving basis pursuit: heuristic
   optimality check and solver comparison", ACM TOMS 41(2), 2015.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..linalg import Matrix, columns, rcond_triangular
from .compression import SupportFit

__all__ = ["support_candidates", "equicorrelation_candidates", "sign", "refine_bp",
           "refine_bp_newton", "refine_lasso", "column_rank_ok", "injective_on_phases"]

#: ``A_S`` counts as injective when its condition number is below this.
_MAX_COND = 1e10

#: An entry is zero, for the empty-support candidate, below this times the x scale.
_ZERO_RTOL = 1e-9


def sign(v: np.ndarray) -> np.ndarray:
    """``v / |v|`` entrywise (0 where v is 0): the real sign or the complex phase."""
    a = np.abs(v)
    out = np.zeros_like(v)
    nz = a > 0
    out[nz] = v[nz] / a[nz]
    return out


def support_candidates(
    x: np.ndarray, *, max_size: int, scale: float
) -> list[np.ndarray]:
    """Plausible supports of an approximate solution, each sorted, at most ``max_size`` long.

    In order: the cut at the largest ratio between consecutive sorted magnitudes
    (when it exceeds 1e3: an interior-point x separates its zeros from its nonzeros
    by several orders of magnitude); the smallest set carrying 99.99 % of
    ``||x||_1`` (the rule of [1]_, which can drop true entries of a high-dynamic-range
    x); the entries above 1e-6 and 1e-9 of the largest; the empty set when all of x
    is below ``1e-9 * scale`` (the LASSO check always tries the empty set first: 0 is
    the solution for large tau, and an interior-point x near 0 can be 1e-6 off there).
    Each is checked by the certificate, none is trusted.
    """
    a = np.abs(np.asarray(x))
    order = np.argsort(-a, kind="stable")
    sa = a[order]
    sizes: list[int] = []
    if sa.size == 0 or sa[0] <= _ZERO_RTOL * scale:
        sizes.append(0)
    if sa.size and sa[0] > 0:
        lim = min(max_size, sa.size - 1)
        if lim >= 1:
            with np.errstate(divide="ignore"):
                ratios = sa[:lim] / np.maximum(sa[1 : lim + 1], np.finfo(float).tiny)
            k = int(np.argmax(ratios))
            if ratios[k] > 1e3:
                sizes.append(k + 1)
        total = float(sa.sum())
        sizes.append(int(np.searchsorted(np.cumsum(sa), (1 - 1e-4) * total)) + 1)
        for rt in (1e-6, 1e-9):
            sizes.append(int(np.count_nonzero(sa > rt * sa[0])))
    seen: set[int] = set()
    out = []
    for k in sizes:
        if k <= max_size and k not in seen:
            seen.add(k)
            out.append(np.sort(order[:k]))
    return out


def equicorrelation_candidates(
    v: np.ndarray, *, max_size: int, max_sets: int = 64
) -> list[np.ndarray]:
    """Supports read off a dual: the top-k of v for every k in its ambiguous band.

    ``v`` is ``|A^* w|`` for a BP dual w, or ``|A^*(y - A x)| / tau`` for LASSO. Every
    solution is supported where ``v = 1`` exactly, and v is accurate even when the
    solver's x is not: an interior-point x on second-order cones keeps its zeros at
    ``sqrt(mu)`` (1e-5 relative measured), too close to small nonzeros for a
    magnitude cut, while its fit ``A x``, hence v, is good to ``mu``. Thresholds alone
    miss supports: on a near-BP LASSO (250 x 1000, alpha = 0.001) the support was the
    top 236 of v, while ``v > 1 - delta`` gave 234, 235 and 237 for delta = 1e-7, 1e-5,
    1e-3. So every k from ``#{v > 1 - 1e-7} - 1`` to ``#{v > 1 - 1e-2}`` is tried, the
    most likely first (closest to ``#{v > 1 - 1e-5}``), at most ``max_sets`` of them.
    """
    order = np.argsort(-v, kind="stable")
    count = {d: int(np.count_nonzero(v > 1.0 - d)) for d in (1e-7, 1e-5, 1e-2)}
    lo, mid, hi = max(count[1e-7] - 1, 0), count[1e-5], min(count[1e-2], max_size)
    ks = sorted(range(lo, hi + 1), key=lambda k: (abs(k - mid), k))[:max_sets]
    return [np.sort(order[:k]) for k in ks]  # k <= hi <= max_size


def _well_conditioned_r(M: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``(Q, R)`` of a thin QR of M when M has full column rank with condition < 1e10.

    The condition number is LAPACK's 1-norm estimate on R (within a factor k of the
    2-norm one): O(k^2) after the QR instead of an SVD, which on m ~ k ~ 1000 (noisy BP
    supports) cost more than the rest of the certificate.
    """
    if M.shape[1] > M.shape[0]:
        return None
    Q, R = np.linalg.qr(M)
    if rcond_triangular(R) <= 1.0 / _MAX_COND:
        return None
    return Q, R


def column_rank_ok(AS: np.ndarray) -> bool:
    """``A_S`` has full column rank with condition number below 1e10."""
    if AS.shape[1] == 0:
        return True
    return _well_conditioned_r(AS) is not None


def injective_on_phases(AS: np.ndarray, s: np.ndarray) -> bool:
    """Is ``c -> A_S diag(s) c`` injective on *real* c (condition number below 1e10)?

    This is what uniqueness needs once the phases s are pinned by a dual certificate:
    every other solution differs from x by ``diag(s) c`` with c real and ``A_S diag(s) c
    = 0``. For real data it is the injectivity of ``A_S``; for complex data it can hold
    up to ``|S| = 2m``.
    """
    k = AS.shape[1]
    if k == 0:
        return True
    B = AS * s[None, :]
    Br = np.vstack([B.real, B.imag]) if np.iscomplexobj(B) else B
    return _well_conditioned_r(Br) is not None


def refine_bp(A: Matrix, y: np.ndarray, support: np.ndarray) -> np.ndarray | None:
    """The least-squares solution on ``support`` (zero elsewhere); None if ``A_S`` is singular."""
    n = A.shape[1]
    x = np.zeros(n, dtype=np.result_type(A.dtype, y, float))
    if support.size == 0:
        return x
    qr = _well_conditioned_r(columns(A, support))
    if qr is None:
        return None
    Q, R = qr
    x[support] = sla.solve_triangular(R, Q.conj().T @ y)
    return x


def refine_bp_newton(
    A: Matrix,
    y: np.ndarray,
    support: np.ndarray,
    x0: np.ndarray,
    w0: np.ndarray,
    max_iter: int = 30,
) -> tuple[np.ndarray, np.ndarray] | None:
    """Solve the BP optimality system on S, ``A_S x_S = y, A_S^* w = x_S/|x_S|``, by Newton.

    In real coordinates the Jacobian in ``(x_S, w)`` is
    ``[[E(A_S), 0], [-D, E(A_S^*)]]`` with ``E`` the real embedding and D the block
    diagonal of ``(I - p p^T) / |x_j|``, ``p`` the unit vector of ``x_j``. Steps are
    least-squares solutions (w is not unique when ``|S| < rank A``). Returns
    ``(x, w)`` when ``||F||`` reaches 1e-13 of the size of its terms, else None.
    """
    m, n = A.shape
    k = support.size
    if k == 0:
        return None
    AS = columns(A, support)
    AH = AS.conj().T
    x = np.asarray(x0[support], dtype=np.complex128).copy()
    w = np.asarray(w0, dtype=np.complex128).copy()
    Er = np.block([[AS.real, -AS.imag], [AS.imag, AS.real]])
    EHr = np.block([[AH.real, -AH.imag], [AH.imag, AH.real]])
    J = np.zeros((2 * m + 2 * k, 2 * k + 2 * m))
    J[: 2 * m, : 2 * k] = Er
    J[2 * m :, 2 * k :] = EHr
    idx = np.arange(k)
    size = float(np.linalg.norm(y)) + np.sqrt(k)
    prev = np.inf
    for it in range(max_iter):
        a = np.abs(x)
        if np.any(a == 0):
            return None
        F1 = AS @ x - y
        F2 = AH @ w - x / a
        F = np.r_[F1.real, F1.imag, F2.real, F2.imag]
        res = float(np.linalg.norm(F))
        if res <= 1e-15 * size:
            break
        if (it >= 3 and res > 0.5 * prev) or (it >= 8 and res > 1e-10 * size):
            # Newton from a good start converges quadratically; anything slower means
            # a wrong support or sign pattern.
            break
        prev = res
        p_r, p_i = x.real / a, x.imag / a
        D = np.zeros((2 * k, 2 * k))
        D[idx, idx] = (1 - p_r * p_r) / a
        D[idx + k, idx + k] = (1 - p_i * p_i) / a
        D[idx, idx + k] = D[idx + k, idx] = -p_r * p_i / a
        J[2 * m :, : 2 * k] = -D
        try:
            d = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:  # w not unique (|S| < rank A): a least-squares step
            d = np.linalg.lstsq(J, -F, rcond=None)[0]
        x = x + d[:k] + 1j * d[k : 2 * k]
        w = w + d[2 * k : 2 * k + m] + 1j * d[2 * k + m :]
        if float(np.linalg.norm(d)) <= 1e-15 * float(np.linalg.norm(np.r_[x, w])):
            break
    a = np.abs(x)
    if np.any(a == 0):
        return None
    res = float(np.linalg.norm(np.r_[np.abs(AS @ x - y), np.abs(AH @ w - x / a)]))
    if res > 1e-13 * size:
        return None
    out = np.zeros(n, dtype=np.complex128)
    out[support] = x
    return out, w


def refine_lasso(
    A: Matrix, y: np.ndarray, tau: float, support: np.ndarray, x0: np.ndarray
) -> np.ndarray | None:
    """The LASSO stationary point on ``support`` with the signs (phases) of ``x0``.

    Returns None when ``A_S`` is singular, Newton does not converge, or the solution
    changes sign (then S or the signs were wrong).
    """
    n = A.shape[1]
    cplx = bool(np.issubdtype(A.dtype, np.complexfloating) or np.iscomplexobj(y))
    x = np.zeros(n, dtype=np.complex128 if cplx else np.float64)
    if support.size == 0:
        return x
    s0 = sign(x0[support])
    if np.any(s0 == 0):
        return None
    if not cplx and SupportFit.gram_path(A, support.size):
        # an operator's closed-form Gram: G_SS and A_S^* y without the m x |S| block
        fit = SupportFit.of(A, support)
        if fit is None:
            return None
        xs = fit.solve_gram(fit.adjoint(y) - tau * s0)
        if np.any(np.sign(xs) != s0):
            return None
        x[support] = xs
        return x
    AS = columns(A, support)
    # Real data: the system is linear in x_S and needs A_S injective. Complex data: the
    # Newton Jacobian is nonsingular exactly when A_S diag(s) is injective on real
    # vectors, which allows |S| up to 2m.
    if not (injective_on_phases(AS, s0) if cplx else column_rank_ok(AS)):
        return None
    G = AS.conj().T @ AS
    b = AS.conj().T @ y
    if not cplx:
        xs = np.linalg.solve(G, b - tau * s0)
        if np.any(np.sign(xs) != s0):
            return None
        x[support] = xs
        return x
    zs = _newton_complex(G, b, tau, np.asarray(x0[support], dtype=np.complex128))
    if zs is None:
        return None
    x[support] = zs
    return x


def _newton_complex(
    G: np.ndarray, b: np.ndarray, tau: float, z: np.ndarray, max_iter: int = 50
) -> np.ndarray | None:
    """Solve ``G z - b + tau z/|z| = 0`` (G Hermitian positive definite) by Newton.

    In real coordinates ``u = (Re z, Im z)`` the Jacobian is the real embedding of G
    plus ``tau (I - p p^T) / |z_j|`` per entry, with ``p = u_j / |u_j|``. Stops when
    the step is at round-off; accepts when ``||F||`` is below 1e-12 of the size of
    its terms.
    """
    k = z.size
    Gr = np.block([[G.real, -G.imag], [G.imag, G.real]])
    g_norm = float(np.linalg.norm(G, 2))
    idx = np.arange(k)

    def residual(v: np.ndarray) -> tuple[np.ndarray, float]:
        a = np.abs(v)
        F = G @ v - b + tau * v / a
        size = g_norm * float(np.linalg.norm(v)) + float(np.linalg.norm(b)) + tau * np.sqrt(k)
        return F, float(np.linalg.norm(F)) / size

    for _ in range(max_iter):
        a = np.abs(z)
        if np.any(a == 0):
            return None
        F, _rel = residual(z)
        J = Gr.copy()
        p_r, p_i = z.real / a, z.imag / a
        J[idx, idx] += tau * (1 - p_r * p_r) / a
        J[idx + k, idx + k] += tau * (1 - p_i * p_i) / a
        J[idx, idx + k] -= tau * p_r * p_i / a
        J[idx + k, idx] -= tau * p_r * p_i / a
        try:
            d = np.linalg.solve(J, -np.r_[F.real, F.imag])
        except np.linalg.LinAlgError:
            return None
        z = z + d[:k] + 1j * d[k:]
        if float(np.linalg.norm(d)) <= 1e-15 * float(np.linalg.norm(z)):
            break
    if np.any(np.abs(z) == 0):
        return None
    return z if residual(z)[1] <= 1e-12 else None
