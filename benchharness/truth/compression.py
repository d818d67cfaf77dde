"""Row compression of a working set's block ``A_W``: a thin QR of its columns, or its Gram matrix.

Every restricted problem of the truth (BP, LASSO, BPDN on the columns W) sees ``A_W``
(m x k) only through ``||A_W x - y||`` or ``A_W x = y``, and those are unchanged, up to
a constant, on k rows: with ``A_W = Q R`` (Q m x k orthonormal),

.. math::

    \\|A_W x - y\\|^2 = \\|R x - c\\|^2 + \\|y - Q c\\|^2, \\qquad c = Q^* y.

:func:`compress_rows` gets ``R`` and ``c`` in one of two ways, and the restricted solve
cannot tell which:

* **dense** (any A): the thin QR of the block ``A_W`` itself, an SVD if R is singular
  (:func:`range_rows`). Costs ``m k`` memory and ``2 m k^2`` flops: at m = 10^5 and
  k = 2048 that is 1.6 GB, which :data:`~.settings.MAX_BLOCK_ENTRIES` refuses.
* **Gram** (an operator whose Gram matrix has a closed form, :func:`~benchharness.linalg.has_gram`:
  the partial DCT, whose ``G_ij = F(|i - j|) + F(i + j + 1)`` costs two lookups an entry):
  ``G = A_W^* A_W = R^* R`` by Cholesky, ``c = R^{-*} A_W^* y`` with ``A_W^* y`` the
  pricing adjoint restricted to W. Q is never formed: ``Q v = A_W R^{-1} v`` is one
  forward product of the operator, and so is the residual ``y - Q c = y - A_W x_ls``,
  which is computed that way (``||y||^2 - ||c||^2`` would lose it to cancellation
  exactly when it is small). Costs ``k^2`` memory, bounded by
  :data:`~.settings.MAX_GRAM_ENTRIES`. A G too ill-conditioned for Cholesky (``cond(G)
  = cond(A_W)^2``) is compressed by its eigenvalues, the rank cut at
  ``GRAM_RANK_RTOL`` (singular values ``1e-6 s_max``: what a Gram matrix resolves).

:class:`Columns` is where a loop draws its columns from; :func:`block_of` and
:func:`grow_block` choose the path per working set (Gram where the operator states one
and ``m |W| > GRAM_FROM``, the dense block otherwise and always once ``|W| > m / 2``:
a Gram path compresses nothing when W reaches the rank). :class:`SupportFit` is the
same choice for the certificates' least squares on a support S.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.sparse.linalg import LinearOperator

from ..linalg import (
    RANK_RTOL,
    Matrix,
    columns,
    gram_block,
    has_gram,
    matvec,
    rcond_triangular,
    rmatvec,
)

__all__ = ["GRAM_FROM", "GRAM_RANK_RTOL", "Rows", "Columns", "GramBlock", "Block",
           "compression_of", "use_gram", "block_of", "grow_block", "compress_rows", "range_rows",
           "compress_columns", "least_norm_dual", "least_squares_dual", "SupportFit"]

#: Entries ``m |W|`` of the dense block from which an operator with a closed-form Gram
#: is compressed through it (below, the thin QR costs less than a millisecond per
#: column and the tests' small operators keep the path they always had).
GRAM_FROM = 1 << 20

#: Eigenvalues of G below ``GRAM_RANK_RTOL * lambda_max`` are dropped: singular values
#: below 1e-6 of the largest are round-off once squared.
GRAM_RANK_RTOL = 1e-12

#: Reciprocal condition number below which R of the thin QR counts as singular.
_RCOND = 1e-10

#: The same for the Cholesky factor of G: its errors grow like ``cond(A_W)^2 eps``.
_GRAM_RCOND = 1e-6


@dataclass(frozen=True, eq=False)
class Rows:
    """``A_W`` and y with rows compressed: ``||A_W x - y||^2 = ||B x - c||^2 + ||residual||^2``.

    ``basis`` (m x rank: an array, or a LinearOperator on the Gram path) maps back
    (``A_W x = basis B x``); None when nothing was compressed (``|W| >= m``: B is
    ``A_W``, c is y, and ``residual`` is 0).
    """

    B: np.ndarray
    c: np.ndarray
    basis: np.ndarray | LinearOperator | None
    rank: int
    residual: np.ndarray
    #: B is upper triangular (the thin QR's R, the Gram path's Cholesky factor)
    upper: bool = False

    def residual_norm(self, y: np.ndarray) -> float:
        """``||y - P y|| / ||y||``: the part of y outside the range of A_W."""
        ny = max(float(np.linalg.norm(y)), np.finfo(float).tiny)
        return float(np.linalg.norm(self.residual)) / ny


@dataclass(frozen=True, eq=False)
class Columns:
    """The columns a loop draws ``A_W`` from: those of ``scale * A`` (the data its solves see).

    Called with indices it gives the dense block; ``has_gram`` says whether A states
    its Gram matrix (then :meth:`gram` gives blocks of it), ``forward`` and ``adjoint``
    are the products of ``scale * A``.
    """

    A: Matrix
    scale: float = 1.0

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.A.shape[0]), int(self.A.shape[1])

    @property
    def dtype(self) -> np.dtype:
        return np.dtype(self.A.dtype)

    @property
    def has_gram(self) -> bool:
        return has_gram(self.A)

    def __call__(self, idx: np.ndarray) -> np.ndarray:
        block = columns(self.A, np.asarray(idx, dtype=np.int64))
        return block if self.scale == 1.0 else block * self.scale

    def gram(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        return gram_block(self.A, left, right) * self.scale ** 2

    def forward(self, idx: np.ndarray, z: np.ndarray) -> np.ndarray:
        """``A[:, idx] z`` by one product of the operator."""
        x = np.zeros(self.shape[1], dtype=np.result_type(self.dtype, z))
        x[idx] = z
        v = matvec(self.A, x)
        return v if self.scale == 1.0 else v * self.scale

    def adjoint(self, v: np.ndarray) -> np.ndarray:
        g = rmatvec(self.A, v)
        return g if self.scale == 1.0 else g * self.scale


class GramBlock:
    """``A_W`` of an operator with a closed-form Gram, held as ``G = A_W^* A_W`` only.

    ``shape`` is the block's (m x |W|); ``forward`` and ``adjoint`` are ``A_W z`` and
    ``A_W^* v``, each one product of the whole operator.
    """

    def __init__(self, source: Columns, W: np.ndarray, G: np.ndarray) -> None:
        self.source, self.W, self.G = source, np.asarray(W, dtype=np.int64), G

    @classmethod
    def build(cls, source: Columns, W: np.ndarray) -> GramBlock:
        W = np.asarray(W, dtype=np.int64)
        return cls(source, W, source.gram(W, W))

    @property
    def shape(self) -> tuple[int, int]:
        return self.source.shape[0], int(self.W.size)

    @property
    def dtype(self) -> np.dtype:
        return self.source.dtype

    def grow(self, new: np.ndarray) -> GramBlock:
        """The block of ``W`` then ``new``: only the new rows and columns of G are computed."""
        new = np.asarray(new, dtype=np.int64)
        cross = self.source.gram(self.W, new)
        corner = self.source.gram(new, new)
        G = np.block([[self.G, cross], [cross.conj().T, corner]])
        return GramBlock(self.source, np.concatenate([self.W, new]), G)

    def take(self, idx: np.ndarray) -> GramBlock:
        """The block of the columns ``W[idx]``."""
        idx = np.asarray(idx, dtype=np.int64)
        return GramBlock(self.source, self.W[idx], self.G[np.ix_(idx, idx)])

    def forward(self, z: np.ndarray) -> np.ndarray:
        return self.source.forward(self.W, z)

    def adjoint(self, v: np.ndarray) -> np.ndarray:
        return self.source.adjoint(v)[self.W]


#: What a restricted-solve loop holds of its working set: the dense m x |W| block, or
#: its Gram matrix.
Block = np.ndarray | GramBlock


def compression_of(block: Block) -> str:
    """How a block is compressed, as ``Truth.info["compression"]`` records it."""
    return "gram" if isinstance(block, GramBlock) else "qr"


def use_gram(source: object, m: int, k: int) -> bool:
    """Is a working set of k columns compressed through the closed-form Gram?"""
    return (isinstance(source, Columns) and source.has_gram and m * k > GRAM_FROM
            and 2 * k <= m)


def block_of(source: object, W: np.ndarray, m: int, dtype: np.dtype | type) -> Block:
    """The block of the columns W as the loop holds it (see the module docstring)."""
    if use_gram(source, m, W.size):
        assert isinstance(source, Columns)
        return GramBlock.build(source, W)
    if W.size == 0:
        return np.zeros((m, 0), dtype=dtype)
    return np.asarray(source(W))  # type: ignore[operator]


def grow_block(source: object, block: Block, W: np.ndarray, new: np.ndarray) -> Block:
    """The block of W then ``new``, from ``block`` (that of W), on the path its size takes."""
    m = block.shape[0]
    if use_gram(source, m, W.size + new.size):
        if isinstance(block, GramBlock):
            return block.grow(new)
        assert isinstance(source, Columns)
        return GramBlock.build(source, np.concatenate([W, new]))
    if isinstance(block, GramBlock):  # past m / 2: the dense block from here on
        return np.asarray(source(np.concatenate([W, new])))  # type: ignore[operator]
    return np.hstack([block, source(new)])  # type: ignore[operator]


def compress_rows(AW: Block, y: np.ndarray) -> Rows:
    """The row compression of ``A_W`` (m x k): thin QR for k < m, SVD if R is singular;
    for a :class:`GramBlock`, Cholesky of G (eigenvalues if G is near singular).

    A restricted solve at m = 10^5 rows would carry a residual variable of 10^5 entries
    (and took longer than the solution needs columns); on ``R`` it has k.
    """
    if isinstance(AW, GramBlock):
        return _gram_rows(AW, y)
    m, k = AW.shape
    if k >= m:
        return Rows(B=AW, c=y, basis=None, rank=m, residual=np.zeros_like(y))
    if k > 0:
        Q, R = np.linalg.qr(AW, mode="reduced")
        if rcond_triangular(R) > _RCOND:
            c = Q.conj().T @ y
            return Rows(B=R, c=c, basis=Q, rank=k, residual=y - Q @ c, upper=True)
    return range_rows(AW, y)


def compress_columns(A: Matrix, W: np.ndarray, y: np.ndarray) -> Rows:
    """:func:`compress_rows` of the columns W of A, on the path :func:`block_of` takes."""
    W = np.asarray(W, dtype=np.int64)
    return compress_rows(block_of(Columns(A), W, int(A.shape[0]),
                                  np.result_type(A.dtype, y, float)), y)


def range_rows(AW: Block, y: np.ndarray) -> Rows:
    """The rows compressed to the numerical range of ``A_W`` (SVD, rank at ``RANK_RTOL``;
    a Gram block's eigenvalues at ``GRAM_RANK_RTOL``): for a rank-deficient block, whose
    equations ``A_W x = y`` are dependent."""
    if isinstance(AW, GramBlock):
        return _gram_range_rows(AW, y, AW.adjoint(y))
    m, k = AW.shape
    if k == 0:
        basis = np.zeros((m, 0), dtype=np.result_type(AW, y))
        return Rows(B=AW[:0], c=basis.conj().T @ y, basis=basis, rank=0, residual=y.copy())
    U, s, Vh = np.linalg.svd(AW, full_matrices=False)
    r = int(np.count_nonzero(s > RANK_RTOL * s[0])) if s[0] > 0 else 0
    basis = U[:, :r]
    c = basis.conj().T @ y
    return Rows(B=s[:r, None] * Vh[:r], c=c, basis=basis, rank=r, residual=y - basis @ c)


def _cholesky(G: np.ndarray) -> np.ndarray | None:
    """Upper R with ``G = R^* R`` when G is safely positive definite, else None."""
    if G.shape[0] == 0:
        return np.zeros((0, 0), dtype=G.dtype)
    try:
        R = sla.cholesky(G, lower=False, check_finite=True)
    except (np.linalg.LinAlgError, ValueError):
        return None
    return R if rcond_triangular(R) > _GRAM_RCOND else None


def _gram_rows(block: GramBlock, y: np.ndarray) -> Rows:
    b = block.adjoint(y)  # A_W^* y
    R = _cholesky(block.G)
    if R is None or block.W.size == 0:
        return _gram_range_rows(block, y, b)
    m, k = block.shape
    dtype = np.result_type(block.G, y)

    def lift(v: np.ndarray) -> np.ndarray:  # Q v = A_W R^{-1} v
        return block.forward(sla.solve_triangular(R, np.ravel(v)))

    def rlift(u: np.ndarray) -> np.ndarray:  # Q^* u = R^{-*} A_W^* u
        return np.asarray(sla.solve_triangular(R, block.adjoint(np.ravel(u)), trans="C"))

    c = np.asarray(sla.solve_triangular(R, b, trans="C"))
    basis = LinearOperator((m, k), matvec=lift, rmatvec=rlift, dtype=dtype)
    # y - A_W x_ls by one forward product, never ||y||^2 - ||c||^2
    return Rows(B=R, c=c, basis=basis, rank=k, residual=y - lift(c), upper=True)


def _gram_range_rows(block: GramBlock, y: np.ndarray, b: np.ndarray) -> Rows:
    """``G = V diag(lam) V^*``: ``B = diag(lam)^{1/2} V^*``, ``Q = A_W V diag(lam)^{-1/2}``."""
    m, k = block.shape
    if k == 0:
        basis0 = np.zeros((m, 0), dtype=np.result_type(block.dtype, y))
        return Rows(B=np.zeros((0, 0)), c=np.zeros(0, dtype=basis0.dtype), basis=basis0,
                    rank=0, residual=y.copy())
    lam, V = np.linalg.eigh(block.G)
    lam, V = lam[::-1], V[:, ::-1]
    r = int(np.count_nonzero(lam > GRAM_RANK_RTOL * lam[0])) if lam[0] > 0 else 0
    root = np.sqrt(lam[:r])
    Vr = V[:, :r]
    dtype = np.result_type(block.G, y)

    def lift(v: np.ndarray) -> np.ndarray:
        return block.forward(Vr @ (np.ravel(v) / root))

    def rlift(u: np.ndarray) -> np.ndarray:
        return np.asarray((Vr.conj().T @ block.adjoint(np.ravel(u))) / root)

    c = (Vr.conj().T @ b) / root
    basis = LinearOperator((m, r), matvec=lift, rmatvec=rlift, dtype=dtype)
    return Rows(B=root[:, None] * Vr.conj().T, c=c, basis=basis, rank=r,
                residual=y - lift(c))


def least_squares_dual(AS: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Least-norm w with ``A_S^* w = s`` (the Fuchs certificate ``A_S (A_S^* A_S)^{-1} s``).

    By a QR of ``A_S`` (``w = Q R^{-*} s``) when it has full column rank, else least squares.
    """
    if 0 < AS.shape[1] <= AS.shape[0]:
        Q, R = np.linalg.qr(AS)
        if rcond_triangular(R) > 1e-10:
            return np.asarray(Q @ sla.solve_triangular(R, s, trans="C"))
    return np.linalg.lstsq(AS.conj().T, s, rcond=None)[0]


def least_norm_dual(AW: Block, S: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(w, A_W^* w)`` for the least-norm w with ``A_S^* w = s`` (S indexes W's columns).

    On a :class:`GramBlock`: ``z = G_SS^{-1} s``, ``w = A_S z`` (one forward product) and
    ``A_W^* w = G_WS z`` from the Gram matrix, no adjoint.
    """
    if isinstance(AW, GramBlock):
        GS = AW.G[np.ix_(S, S)]
        R = _cholesky(GS)
        if R is not None:
            z = sla.cho_solve((R, False), s)
        else:
            z = np.linalg.lstsq(GS, s, rcond=None)[0]
        return AW.take(S).forward(z), AW.G[:, S] @ z
    w = least_squares_dual(AW[:, S], s)
    return w, rmatvec(AW, w)


class SupportFit:
    """``A_S`` of full column rank, factored for least squares on S and least-norm duals.

    A dense thin QR of the columns; or, for an operator with a closed-form Gram and
    ``m |S| > GRAM_FROM``, the Cholesky factor of ``G_SS`` (``A_S`` never formed, each
    solve one product of the operator). :meth:`of` gives None when ``A_S`` is singular
    or ill-conditioned (the certificates then try their own fallbacks).
    """

    def __init__(self, A: Matrix, S: np.ndarray, R: np.ndarray, Q: np.ndarray | None) -> None:
        self.A, self.S, self.R, self.Q = A, S, R, Q

    @classmethod
    def of(cls, A: Matrix, S: np.ndarray) -> SupportFit | None:
        S = np.asarray(S, dtype=np.int64)
        m = int(A.shape[0])
        if S.size == 0 or S.size > m:
            return None
        if cls.gram_path(A, S.size):
            R = _cholesky(gram_block(A, S, S))
            return None if R is None else cls(A, S, R, None)
        Q, R = np.linalg.qr(columns(A, S))
        return cls(A, S, R, Q) if rcond_triangular(R) > _RCOND else None

    @staticmethod
    def gram_path(A: Matrix, k: int) -> bool:
        return has_gram(A) and int(A.shape[0]) * k > GRAM_FROM

    @property
    def gram(self) -> np.ndarray:
        """``A_S^* A_S``."""
        return self.R.conj().T @ self.R

    def adjoint(self, v: np.ndarray) -> np.ndarray:
        """``A_S^* v``."""
        if self.Q is not None:
            return self.R.conj().T @ (self.Q.conj().T @ v)
        return rmatvec(self.A, v)[self.S]

    def solve(self, y: np.ndarray) -> np.ndarray:
        """The least-squares x_S of ``A_S x_S ~ y``."""
        if self.Q is not None:
            return np.asarray(sla.solve_triangular(self.R, self.Q.conj().T @ y))
        return self.solve_gram(rmatvec(self.A, y)[self.S])

    def solve_gram(self, rhs: np.ndarray) -> np.ndarray:
        """``(A_S^* A_S)^{-1} rhs``."""
        return np.asarray(sla.cho_solve((self.R, False), rhs))

    def least_norm(self, s: np.ndarray) -> np.ndarray:
        """The least-norm w (m,) with ``A_S^* w = s``."""
        if self.Q is not None:
            return np.asarray(self.Q @ sla.solve_triangular(self.R, s, trans="C"))
        z = self.solve_gram(s)
        x = np.zeros(int(self.A.shape[1]), dtype=np.result_type(self.A.dtype, z))
        x[self.S] = z
        return matvec(self.A, x)
