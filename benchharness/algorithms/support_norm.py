"""The ``||A_E||_2`` oracle of GeLMA's support rule: for index sets E of one problem.

Exact when the Gram matrix of A can be had cheaply: from an operator's ``gram(left,
right)`` closed form (the partial DCT: two lookups per entry), or from the columns of a
dense A or of an operator with ``columns(idx)``. The Gram matrix of the columns met so far
is kept and extended by the new ones only, so the successive E of a run never recompute a
block; ``||A_E||^2`` is the top eigenvalue of its E block: every eigenvalue of small
blocks, Lanczos warm-started from the last top eigenvector above
:attr:`.SupportSettings.bound_min_support` columns. Otherwise, or once the kept Gram matrix
would pass :attr:`.SupportSettings.kept_entries`, a power iteration on ``P_E A^* A P_E``
warm-started from the last vector (a lower bound, hence the back-off and an inflation).
Never above ``||A||``. :meth:`SupportNorm.bound` is an upper bound of a grown E from the
exact value of a subset of it, without an eigenvalue problem of E's size.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.sparse.linalg

from ..problem import Problem
from .norms import column_norms
from .step_settings import SETTINGS, SupportSettings

__all__ = ["SupportNorm", "as_indices"]


class SupportNorm:
    """``||A_E||_2`` for index sets E of one problem (module notes).

    The kept Gram matrix grows by ``|K| |N|`` entries for N new columns, K kept (each a
    lookup or an m-term product); its rows are the union of the E met.
    """

    def __init__(self, problem: Problem, settings: SupportSettings | None = None) -> None:
        self.problem = problem
        self.settings = SETTINGS if settings is None else settings
        A = problem.A
        self._columns = ((lambda idx: A[:, idx]) if not problem.is_operator
                         else getattr(A, "columns", None))
        self._gram = getattr(A, "gram", None) if problem.is_operator else None
        self.norm = float(problem.norm)
        self._pos = np.full(problem.n, -1, dtype=np.int64)  # index -> row of the Gram
        self._kept = np.empty(0, dtype=np.int64)  # the indices of the Gram's rows
        self._B = np.empty((problem.m, 0), dtype=problem.dtype)  # room for the columns met
        # room for the kept Gram matrix, grown geometrically: it is the (used x used)
        # top-left corner (_G), extended in place instead of copied at each growth
        self._room = np.empty((0, 0), dtype=problem.dtype)
        self._top_vector = np.empty(0, dtype=problem.dtype)  # over the Gram's rows
        self._v: np.ndarray | None = None  # the power iteration's last vector

    def __call__(self, E: np.ndarray) -> float:
        """``||A_E||_2`` for E a boolean mask (n,) or its indices, ascending."""
        idx = as_indices(E)
        if idx.size == 0:
            return 0.0
        if (idx.size >= self.settings.bound_min_support and self._extend(idx)
                and idx.size == self._kept.size):
            # E is every column kept (E only grew): its Gram block is the kept matrix
            # itself in the kept order (a permutation of E's, the same spectrum), copied
            # whole instead of gathered (Lanczos on the strided view runs 2x slower)
            kept = np.ascontiguousarray(self._G)
            return min(math.sqrt(max(self._top(kept, self._kept), 0.0)), self.norm)
        G = self._block(idx, idx)
        if G is not None:
            return min(math.sqrt(max(self._top(G, idx), 0.0)), self.norm)
        return self._power(idx)

    def _top(self, G: np.ndarray, idx: np.ndarray) -> float:
        """The top eigenvalue of the Gram block G of the columns idx.

        Small blocks: every eigenvalue (``|E|^3`` work, exact to round-off). From
        ``bound_min_support`` columns on, Lanczos (ARPACK) to a residual of
        ``lanczos_rtol``, started from the last top eigenvector on the columns it
        shares with idx: the successive E of a run differ by a few columns, so it
        converges in a few restarts, where the dense problem costs ``|E|^3`` each time.
        Lanczos finds the top of the spectrum first and the residual bounds the distance
        to an eigenvalue, so the value is raised by it; a value short of the top (only if
        the start vector nearly misses its eigenvector) makes the step too large by the
        gap, as the power iteration of operators without a Gram matrix can, and the
        back-off is there for both. An ARPACK failure falls back to the dense problem.
        """
        if idx.size < self.settings.bound_min_support:
            return float(np.linalg.eigvalsh(G)[-1])
        pos = self._pos[idx]
        kept = bool(np.all(pos >= 0))  # else G came from the operator's gram directly
        v0 = self._top_vector[pos] if kept else np.zeros(0)
        if not np.any(v0):
            v0 = np.ones(idx.size, dtype=G.dtype)
        try:
            vals, vecs = scipy.sparse.linalg.eigsh(G, k=1, which="LA", v0=v0,
                                                   tol=self.settings.lanczos_rtol)
        except scipy.sparse.linalg.ArpackError:  # no convergence, or no shift applied
            return float(np.linalg.eigvalsh(G)[-1])
        if kept:
            self._top_vector[:] = 0
            self._top_vector[pos] = vecs[:, 0]
        top = float(vals[0])
        return top * (1.0 + self.settings.lanczos_rtol)

    @property
    def _G(self) -> np.ndarray:
        """The kept Gram matrix (a view of its room)."""
        used = self._kept.size
        return self._room[:used, :used]

    def _block(self, left: np.ndarray, right: np.ndarray) -> np.ndarray | None:
        """The Gram block ``(A^* A)[left][:, right]`` from the kept Gram matrix, extended
        as needed; from the operator's ``gram`` directly once the kept one would be too
        large; None when neither ``gram`` nor columns are available."""
        if self._extend(np.union1d(left, right)):
            return self._G[np.ix_(self._pos[left], self._pos[right])]
        if self._gram is not None and left.size * right.size <= self.settings.kept_entries:
            return np.asarray(self._gram(left, right), dtype=self.problem.dtype)
        return None

    def bound(self, base: np.ndarray, E: np.ndarray, base_norm: float) -> float | None:
        """An upper bound on ``||A_E||_2`` from ``||A_B||_2 = base_norm`` of a subset
        ``B = base`` of E, without an eigenvalue problem of E's size (B and E boolean
        masks or indices, ascending).

        With ``N = E \\ B``, the Gram matrix of ``A_E`` is ``[[G_BB, G_BN], [G_NB, G_NN]]``;
        its top eigenvalue is at most that of the 2 x 2 matrix of the blocks' norms,
        ``[[a, q], [q, b]]`` with ``a = ||A_B||^2``, ``b = ||A_N||^2`` and ``q =
        ||G_BN||_2``: ``(a + b) / 2 + sqrt(((a - b) / 2)^2 + q^2)``. ``q^2`` is the top
        eigenvalue of ``G_NB G_BN``, an ``|N| x |N|`` matrix (N is the few columns that
        joined since B was estimated): for incoherent columns q is of the order of
        ``sqrt(|B|)`` times the coherence where ``||G_BN||_F`` (the bound of earlier
        versions) is ``sqrt(|B| |N|)`` times it, so the bound stays within a few per cent
        of the exact value as E grows by a fraction. None when no Gram block can be had
        (an operator without ``gram`` or ``columns``, too many kept) or N is large.
        """
        base = as_indices(base)
        new = np.setdiff1d(as_indices(E), base, assume_unique=True)
        if new.size == 0:
            return base_norm
        if new.size > self.settings.bound_new_max:
            return None
        G_nn = self._block(new, new)
        G_bn = self._block(base, new)
        if G_nn is None or G_bn is None:
            return None
        b = _top_eigenvalue(G_nn)
        # q^2 from the smaller of the two Gram matrices of G_BN (the same top eigenvalue)
        q2 = (0.0 if not G_bn.size else _top_eigenvalue(
            G_bn.conj().T @ G_bn if G_bn.shape[1] <= G_bn.shape[0] else G_bn @ G_bn.conj().T))
        a = base_norm * base_norm
        top = (a + b) / 2.0 + math.sqrt(((a - b) / 2.0) ** 2 + q2)
        return min(math.sqrt(top), self.norm)

    def _extend(self, idx: np.ndarray) -> bool:
        """Make every column of idx part of the kept Gram matrix; False if too large or
        neither ``gram`` nor columns are available."""
        new = idx[self._pos[idx] < 0]
        if new.size == 0:
            return True
        if self._gram is None and self._columns is None:
            return False
        used, m = self._kept.size, self.problem.m
        total = used + new.size
        most = self.settings.kept_entries
        if total * total > most or (self._gram is None and m * total > most):
            return False
        if self._gram is not None:  # the closed form: no columns needed
            BC = np.asarray(self._gram(self._kept, new), dtype=self.problem.dtype)
            CC = np.asarray(self._gram(new, new), dtype=self.problem.dtype)
        else:
            if total > self._B.shape[1]:  # grow the room geometrically: no copy a call
                room = min(max(2 * total, 16), max(most // m, total))
                B = np.empty((m, room), dtype=self.problem.dtype, order="F")
                B[:, :used] = self._B[:, :used]
                self._B = B
            C = np.asarray(self._columns(new), dtype=self.problem.dtype)  # type: ignore[misc]
            BC = self._B[:, :used].conj().T @ C
            CC = C.conj().T @ C
            self._B[:, used:total] = C
        if total > self._room.shape[0]:
            cap = min(max(2 * total, 64), max(math.isqrt(most), total))
            room = np.empty((cap, cap), dtype=self.problem.dtype)
            room[:used, :used] = self._room[:used, :used]
            self._room = room
        self._room[:used, used:total] = BC
        self._room[used:total, :used] = BC.conj().T
        self._room[used:total, used:total] = CC
        self._pos[new] = used + np.arange(new.size)
        self._kept = np.concatenate([self._kept, new])
        self._top_vector = np.concatenate([self._top_vector, np.zeros(new.size, self._room.dtype)])
        return True

    def _power(self, idx: np.ndarray) -> float:
        p, steps, rtol = self.problem, self.settings.power_steps, self.settings.power_rtol
        mask = np.zeros(p.n, dtype=bool)
        mask[idx] = True
        v = self._v
        if v is None or not np.any(v[mask]):
            v = np.random.default_rng(0).standard_normal(p.n).astype(p.dtype)
        v = np.where(mask, v, 0)
        v /= _norm(v)
        est = 0.0
        for _ in range(steps):
            w = p.rmatvec(p.matvec(v)) * mask
            wn = _norm(w)
            if wn == 0.0:
                return 0.0
            new = math.sqrt(wn)
            v = w / wn
            if abs(new - est) <= rtol * new:
                est = new
                break
            est = new
        self._v = v
        # a power iteration approaches from below
        return min(self.settings.power_inflation * est, self.norm)


def _top_eigenvalue(G: np.ndarray) -> float:
    """The top eigenvalue of a Hermitian positive semi-definite G (0 when round-off
    makes it negative): LAPACK's ``?syevr``/``?heevr`` asked for that one alone, which
    skips the rest of the spectrum after the reduction to tridiagonal form, to the same
    accuracy (its effect on a run: ``benchmarks/bench_algorithms.py`` section 1c)."""
    n = G.shape[0]
    top = scipy.linalg.eigh(G, eigvals_only=True, subset_by_index=[n - 1, n - 1],
                            driver="evr", check_finite=False)
    return max(float(top[0]), 0.0)


def as_indices(E: np.ndarray) -> np.ndarray:
    """The indices of a boolean mask, or E itself when it holds indices already."""
    return np.flatnonzero(E) if E.dtype == bool else E


def _norm(v: np.ndarray) -> float:
    """``||v||_2`` of a long vector on the calling thread (see :mod:`.norms`)."""
    return float(column_norms(v[:, None])[0])
