"""Planted sparse signals with a dual certificate of BP uniqueness (shared by two families).

For ``x`` supported on ``S`` with signs (phases) ``s = x_S / |x_S|``, ``x`` is the unique
solution of ``min ||z||_1 s.t. A z = A x`` when

1. ``A_S`` has full column rank, and
2. some ``w`` satisfies ``A_S^* w = s`` and ``||A_{S^c}^* w||_inf < 1`` (strictly).

(Fuchs 2004; the standard dual-certificate argument: for ``z = x + h``, ``A h = 0``,
``||z||_1 >= ||x||_1 + (1 - ||A_{S^c}^* w||_inf) ||h_{S^c}||_1`` and ``h_{S^c} = 0`` forces
``h = 0`` by 1.) The margin ``1 - ||A_{S^c}^* w||_inf`` measures how robust that is.

We try the minimum-norm certificate ``w0 = A_S (A_S^* A_S)^{-1} s`` first (a closed form),
and when its margin falls short, the certificate of largest margin,

    t* = min t  s.t.  A_S^* w = s,  |a_j^* w| <= t  (j not in S),

an LP for real data (HiGHS) and an SOCP for complex data (CVXPY + Clarabel), solved
over ``w = w0 + N z`` with ``N`` an orthonormal basis of ``null(A_S^*)`` so the equality
holds to round-off (:func:`benchharness.linalg.largest_margin_dual`, the program the
truth's certificate uses too). The margin is always recomputed from the returned ``w``: the
stored certificate is checked, not trusted.

**On an operator** (``matrix="partial_dct"``: m random rows of the orthonormal n-point
DCT-II, real, the ``partial_dct`` family's operator) nothing of size m x n exists. The
minimum-norm certificate needs only ``A_S`` (k columns, from the closed form of the
DCT's entries) and one adjoint product: ``w0 = Q_1 R^{-T} s`` from the thin QR of
``A_S``, then ``g = A^T w0`` by the transform gives both checks, ``g_S = s`` (the
residual, which also tests ``A_S`` against the transform) and the margin
``1 - max_{j not in S} |g_j|``. The largest-margin LP would have n constraints and a
basis of ``null(A_S^T)`` of size m x (m - k); instead a draw whose minimum-norm margin
falls short is redrawn (rows and signal), as any draw without a certificate is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import InvalidParameter
from ..linalg import largest_margin_dual
from ._common import is_real
from ._signal import check_sizes
from .partial_dct import PartialDCT

__all__ = ["Planted", "Certificate", "DYNAMIC_RANGES", "MATRICES", "OPERATOR_MATRICES",
           "check_params", "certify", "certify_operator", "plant"]

#: ``low``: magnitudes uniform on [1, 2]; ``high``: log-uniform on [1, 1e5], the dynamic
#: range of the Lorenz-Pfetsch-Tillmann BP test set.
DYNAMIC_RANGES = ("low", "high")
MATRICES = ("gaussian", "bernoulli", "partial_dct")
#: Matrices that are operators (never formed): minimum-norm certificate only, real only.
OPERATOR_MATRICES = ("partial_dct",)

#: Draws tried before giving up on a certificate of the requested margin.
MAX_ATTEMPTS = 25

#: ``A_S`` counts as rank-deficient beyond this condition number: uniqueness would then
#: hold only on paper.
MAX_COND = 1e8

#: Entries ``m k`` of ``A_S`` beyond which an operator's certificate is computed from
#: its closed-form Gram block instead of a thin QR of ``A_S``.
GRAM_PLANT = 1 << 24


@dataclass(frozen=True)
class Planted:
    """A matrix, a planted signal and the certificate proving it the unique BP solution."""

    A: np.ndarray | PartialDCT
    x: np.ndarray
    support: np.ndarray
    signs: np.ndarray
    w: np.ndarray
    margin: float
    method: str  # "min_norm", "lp" or "socp"
    cond: float  # cond(A_S), 2-norm
    attempts: int
    residual: float  # max |A_S^* w - s|

    def meta(self) -> dict[str, object]:
        """The certificate as problem metadata (``certificate_w`` is an ndarray).

        An operator adds what the ``partial_dct`` family states about it: ``rows``,
        ``rank = m`` and ``norm = 1``.
        """
        out: dict[str, object] = dict(
            support=[int(i) for i in self.support],
            certificate_w=self.w,
            certificate_margin=self.margin,
            certificate_method=self.method,
            certificate_residual=self.residual,
            cond_AS=self.cond,
            attempts=self.attempts,
        )
        if isinstance(self.A, PartialDCT):
            out.update(rows=self.A.rows, rank=int(self.A.shape[0]), norm=1.0)
        return out


def check_params(m: int, n: int, k: int, complex_: bool, dynamic_range: str, matrix: str,
                 min_margin: float) -> None:
    check_sizes(m, n, k)
    if not isinstance(complex_, bool):
        raise InvalidParameter(f"complex must be true or false, got {complex_!r}")
    if dynamic_range not in DYNAMIC_RANGES:
        raise InvalidParameter(
            f"dynamic_range must be one of {', '.join(DYNAMIC_RANGES)}, got {dynamic_range!r}"
        )
    if matrix not in MATRICES:
        raise InvalidParameter(f"matrix must be one of {', '.join(MATRICES)}, got {matrix!r}")
    if matrix in OPERATOR_MATRICES and complex_:
        raise InvalidParameter(f"matrix {matrix!r} is real: complex must be false")
    if not (is_real(min_margin) and 0 <= min_margin < 1):
        raise InvalidParameter(f"min_margin must be in [0, 1), got {min_margin!r}")


def _matrix(rng: np.random.Generator, m: int, n: int, kind: str, complex_: bool) -> np.ndarray:
    """Unit-norm columns: normalized Gaussian, or +-1/sqrt(m) (+-1 +-i over sqrt(2m))."""
    if kind == "gaussian":
        A = rng.standard_normal((m, n))
        if complex_:
            A = A + 1j * rng.standard_normal((m, n))
        return A / np.linalg.norm(A, axis=0)
    A = rng.choice(np.array([-1.0, 1.0]), size=(m, n))
    if complex_:
        A = (A + 1j * rng.choice(np.array([-1.0, 1.0]), size=(m, n))) / np.sqrt(2.0)
    return A / np.sqrt(m)


def _signal(rng: np.random.Generator, n: int, k: int, dynamic_range: str, complex_: bool
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    support = np.sort(rng.choice(n, size=k, replace=False))
    if dynamic_range == "low":
        mag = rng.uniform(1.0, 2.0, k)
    else:
        mag = 10.0 ** rng.uniform(0.0, 5.0, k)
    if complex_:
        signs = np.exp(2j * np.pi * rng.random(k))
    else:
        signs = rng.choice(np.array([-1.0, 1.0]), size=k)
    x = np.zeros(n, dtype=np.complex128 if complex_ else np.float64)
    x[support] = mag * signs
    return x, support, signs


def _margin(A: np.ndarray, support: np.ndarray, w: np.ndarray) -> float:
    off = np.ones(A.shape[1], dtype=bool)
    off[support] = False
    return 1.0 - float(np.max(np.abs(A[:, off].conj().T @ w)))


def _factor(AS: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``A_S = Q_1 R`` and ``N = Q_2``, an orthonormal basis of ``null(A_S^*)`` (one QR)."""
    k = AS.shape[1]
    Q, R = np.linalg.qr(AS, mode="complete")
    return Q[:, :k], R[:k], Q[:, k:]


@dataclass(frozen=True)
class Certificate:
    """A dual certificate for one support and sign pattern, and what it proves.

    ``margin = 1 - max_{j not in S} |a_j^* w|`` (``-inf`` with a zero w when ``A_S`` is
    numerically rank-deficient: no certificate); ``method`` is ``"min_norm"``, ``"lp"``,
    ``"socp"`` or ``"none"``; ``cond`` is ``cond(A_S)`` (2-norm); ``residual`` is
    ``max |A_S^* w - s|``.
    """

    w: np.ndarray
    margin: float
    method: str
    cond: float
    residual: float


def certify(A: np.ndarray, support: np.ndarray, signs: np.ndarray, min_margin: float
            ) -> Certificate:
    """A certificate for x's support and signs on a dense A.

    The minimum-norm certificate when its margin is positive and at least
    ``min_margin``; otherwise the largest-margin one (``"lp"`` or ``"socp"``).
    """
    w, margin, method, cond = _certify_dense(A, support, signs, min_margin)
    residual = float(np.max(np.abs(A[:, support].conj().T @ w - signs)))
    return Certificate(w, margin, method, cond, residual)


def _certify_dense(A: np.ndarray, support: np.ndarray, signs: np.ndarray, min_margin: float
                   ) -> tuple[np.ndarray, float, str, float]:
    # The optimizers' tolerances are absolute: work with A / c, c its largest column
    # norm (a certificate w_c for A / c gives w = w_c / c for A; margins are equal).
    c = float(np.max(np.linalg.norm(A, axis=0)))
    A = A / c
    AS = A[:, support]
    cond = float(np.linalg.cond(AS))
    if not cond < MAX_COND:
        return np.zeros(A.shape[0], dtype=A.dtype), -math.inf, "none", cond
    Q1, R, N = _factor(AS)
    # w0 = A_S (A_S^* A_S)^{-1} s = Q_1 R^{-*} s, and A_S^* w0 = R^* Q_1^* Q_1 R^{-*} s = s.
    w0 = Q1 @ scipy.linalg.solve_triangular(R, signs, trans="C")
    margin0 = _margin(A, support, w0)
    if margin0 > 0 and margin0 >= min_margin:
        return w0 / c, margin0, "min_norm", cond
    off = np.ones(A.shape[1], dtype=bool)
    off[support] = False
    w = largest_margin_dual(A[:, off], w0, N)
    margin = _margin(A, support, w)
    if margin < margin0:  # cannot happen beyond the optimizer's tolerance; keep the better
        return w0 / c, margin0, "min_norm", cond
    return w / c, margin, "socp" if np.iscomplexobj(A) else "lp", cond


def certify_operator(A: PartialDCT, support: np.ndarray, signs: np.ndarray) -> Certificate:
    """The minimum-norm certificate on an operator.

    ``A_S`` from the closed form (:meth:`PartialDCT.columns`), ``w = Q_1 R^{-T} s`` from
    its thin QR, then one adjoint ``g = A^T w``: ``residual = max |g_S - s|`` and
    ``margin = 1 - max_{j not in S} |g_j|`` (``-inf`` with a zero w when ``A_S`` is
    numerically rank-deficient). A large ``A_S`` (``m k > GRAM_PLANT``) is never formed:
    its Gram block ``G = A_S^T A_S`` has a closed form (:meth:`PartialDCT.gram`), the
    singular values of ``A_S`` are the square roots of G's eigenvalues, and
    ``w = A_S G^{-1} s`` is one forward product (measured at 10^5 x 10^6, k = 1000 on a
    loaded 2-core machine: the draw took 53 s through the 800 MB block's QR, 6.6 s and
    240 MB peak through the Gram).
    """
    if A.shape[0] * support.size > GRAM_PLANT:
        G = A.gram(support, support)
        lam = np.linalg.eigvalsh(G)
        cond = float(np.sqrt(lam[-1] / lam[0])) if lam[0] > 0 else math.inf
        if not cond < MAX_COND:
            return Certificate(np.zeros(A.shape[0]), -math.inf, "none", cond, math.inf)
        z = np.zeros(A.shape[1])
        z[support] = scipy.linalg.solve(G, signs, assume_a="pos")
        w = A.matvec(z)
    else:
        AS = A.columns(support)
        Q1, R = np.linalg.qr(AS, mode="reduced")
        cond = float(np.linalg.cond(R))  # the singular values of A_S are those of R
        if not cond < MAX_COND:
            return Certificate(np.zeros(A.shape[0]), -math.inf, "none", cond, math.inf)
        w = Q1 @ scipy.linalg.solve_triangular(R, signs, trans="T")
    g = A.rmatvec(w)
    residual = float(np.max(np.abs(g[support] - signs)))
    g[support] = 0.0
    return Certificate(w, 1.0 - float(np.max(np.abs(g))), "min_norm", cond, residual)


def plant(rng_a: np.random.Generator, rng_x: np.random.Generator, *, m: int, n: int, k: int,
          complex_: bool, dynamic_range: str, matrix: str, min_margin: float) -> Planted:
    """Draw (A, x) until x has a certificate of margin > 0 and >= ``min_margin``."""
    best = -math.inf
    for attempt in range(1, MAX_ATTEMPTS + 1):
        if matrix in OPERATOR_MATRICES:
            # the partial_dct family's draw: m distinct rows, sorted
            op = PartialDCT(n, np.sort(rng_a.choice(n, size=m, replace=False)))
            x, support, signs = _signal(rng_x, n, k, dynamic_range, complex_)
            cert = certify_operator(op, support, signs)
            A: np.ndarray | PartialDCT = op
        else:
            dense = _matrix(rng_a, m, n, matrix, complex_)
            x, support, signs = _signal(rng_x, n, k, dynamic_range, complex_)
            cert = certify(dense, support, signs, min_margin)
            A = dense
        if cert.margin > 0 and cert.margin >= min_margin:
            return Planted(A, x, support, signs, cert.w, cert.margin, cert.method, cert.cond,
                           attempt, cert.residual)
        best = max(best, cert.margin)
    raise InvalidParameter(
        f"no dual certificate with margin >= {min_margin:g} in {MAX_ATTEMPTS} draws of a "
        f"{m} x {n} {matrix} matrix with k={k} (best margin {best:.3g}): BP does not "
        "recover such signals reliably; lower k, raise m, or lower min_margin"
    )
