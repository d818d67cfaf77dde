"""The iteration's elementwise work in one pass over memory, for iterates of at least
:data:`FUSED_MIN_ROWS` rows.

Why
---
At n = 10^5 an (n, 1) iterate is 800 KB: the two fast transforms of an iteration push
it out of a core's L2 cache, and numpy reads it back from memory at every pass, with a
temporary for most. The threshold step is four passes (``G *= mu``, ``G += X``, the
clip and the subtraction; FISTA's extrapolation two more), the history row three
(``X != 0``, its count, its indices) and a gather of the nonzeros for the errors: on a
partial DCT at 2·10^4 x 10^5, about a fifth of an iteration whose target is 1.3 times its two
transforms (``benchmarks/bench_algorithms.py`` measures both). Compiled loops (numba) do
the step in one pass and the history row in another (:func:`threshold_step`,
:func:`scan_columns`).

Small iterates
--------------
Below :data:`FUSED_MIN_ROWS` the iterate stays in the caches, but the step's numpy
passes are seven calls for complex data (the modulus, the factor's three, the product,
the gradient step's two), each a few microseconds: on the paper's 100 x 1681 imaging
matrix about a tenth of the iteration's two products. The compiled step is one call, so
small iterates take it too (:func:`threshold_step`) where it gives numpy's values bit
for bit: :func:`small_route`, checked once a process. Where it does, the history's rows
of small iterates are measured by the compiled scan too, a block of deferred rows a call
(:func:`scan_block`, :mod:`.history`).

What stays the same
-------------------
The step is bit for bit the numpy route's: the same products and sums in the same
order, no fused multiply-add but the one numpy's complex modulus has
(:func:`._kernels.modulus`; ``tests/algorithms/test_fused.py`` compares the two). On a
machine where numpy forms the modulus otherwise, small iterates keep numpy's passes and
large complex ones may differ from them by an ulp of ``|v|``. The scan's sums (l1 norm,
errors) are the same terms summed in another order, so the recorded values move by
round-off; so do those measured on rows known to hold the iterate
(:func:`scan_held_columns`).

The first call in a process imports numba and compiles the loops, or loads them from
numba's cache (beside this module, or numba's user cache when that is read-only): a few
seconds the first time, about half a second in each new process after that (0.37 s of it
numba's import).
"""

from __future__ import annotations

import functools
import math
from types import ModuleType
from typing import Any

import numpy as np

from .prox import gradient_step, soft_threshold_positive

__all__ = ["FUSED_MIN_ROWS", "takes_fused", "fused_layout", "small_route", "threshold_step",
           "scan_columns", "scan_held_columns", "scan_block", "rows_above_outside",
           "above_outside", "warm_up"]

#: From this many rows on, the compiled loops; below, numpy's passes (an iterate of
#: 2^14 floats is 128 KB, which the caches keep across the transforms).
FUSED_MIN_ROWS = 2**14

_DTYPES = (np.dtype(np.float64), np.dtype(np.complex128))


@functools.cache
def _kernels() -> ModuleType:
    from . import _kernels as kernels  # numba: imported on the first large iterate
    return kernels


def takes_fused(X: np.ndarray) -> bool:
    """Whether a 2-D array takes the compiled route: at least :data:`FUSED_MIN_ROWS` rows,
    C order, float64 or complex128 (every iterate of a method here)."""
    return X.ndim == 2 and X.shape[0] >= FUSED_MIN_ROWS and fused_layout(X)


def fused_layout(X: np.ndarray) -> bool:
    """Whether a 2-D array has the layout the compiled loops take, whatever its size:
    C order, float64 or complex128."""
    return X.ndim == 2 and X.flags.c_contiguous and X.dtype in _DTYPES


@functools.cache
def small_route() -> bool:
    """Whether iterates below :data:`FUSED_MIN_ROWS` take the compiled step: whether it
    gives numpy's passes' values bit for bit on a probe, real and complex, with and
    without momentum (the complex modulus is the one in doubt: :func:`._kernels.modulus`).
    Checked once a process."""
    rng = np.random.default_rng(20120427)
    size = 4099  # no vector width divides it: the loops' tails are probed too
    for complex_data in (False, True):
        X, G, D = (rng.standard_normal((size, 1)) * 10.0 ** rng.integers(-3, 4, (size, 1))
                   for _ in range(3))
        if complex_data:
            X, G, D = (A + 1j * rng.standard_normal((size, 1)) for A in (X, G, D))
            G[::5] = G[::5].real  # pure real and imaginary entries, zeros, tiny and huge
            G[1::5] = 1j * G[1::5].imag
            G[2::97] = 0.0
            G[3::89] *= 1e-300
            G[4::83] *= 1e300
        for momentum in (False, True):
            expected = soft_threshold_positive(gradient_step(
                D * 0.4 + X if momentum else X, 0.7, G.copy()), 0.9)
            got = _compiled_step(X, 0.7, G.copy(), 0.9, D.copy() if momentum else None, 0.4)
            if got.tobytes() != expected.tobytes():
                return False
    return True


def _per_column(v: Any, k: int) -> np.ndarray:
    """A float scalar or per-column array (k,), (1,) or the (rows, k) form of
    :func:`.prox.expand_thresholds` (constant along its rows) as a C-order (k,) array."""
    if isinstance(v, float):  # a step h: no array conversions, each a few microseconds
        return np.array([v] * k)
    v = np.asarray(v, dtype=np.float64)
    if v.ndim == 2:
        v = v[0]
    if v.shape != (k,):
        v = np.broadcast_to(v, (k,))
    return v if v.flags.c_contiguous else np.ascontiguousarray(v)


def _as_floats(X: np.ndarray) -> tuple[np.ndarray, int]:
    """A C-order array (any number of axes) flat as floats, and the floats per entry (1
    real, 2 complex)."""
    flat = X.reshape(-1)
    return (flat.view(np.float64), 2) if X.dtype.kind == "c" else (flat, 1)


def threshold_step(X: np.ndarray, mu: Any, G: np.ndarray, a: Any, *,
                   D: np.ndarray | None = None, beta: float = 0.0) -> np.ndarray:
    """``eta_a(X + mu G)`` in G's buffer (G is used up): the proximal gradient step.

    With ``D``, the step from FISTA's extrapolated point: ``eta_a((beta D + X) + mu G)``
    (D may be used up too). ``mu`` and ``a`` are a number or per column ((k,), or the
    (rows, k) thresholds of :func:`.prox.expand_thresholds`); ``a > 0``
    (:func:`.prox.soft_threshold_positive`). One compiled pass for arrays of the
    :func:`fused_layout`, large or where :func:`small_route` holds; numpy's passes
    otherwise (the same values: module notes).
    """
    # spelled out, not a generator over the arrays: this runs every iteration
    if (fused_layout(G) and X.dtype == G.dtype and X.flags.c_contiguous
            and (D is None or (D.dtype == G.dtype and D.flags.c_contiguous))
            and (G.shape[0] >= FUSED_MIN_ROWS or small_route())):
        return _compiled_step(X, mu, G, a, D, beta)
    if D is not None:
        D *= beta  # xi = x_k + beta (x_k - x_{k-1}), in D's buffer
        D += X
        X = D
    return soft_threshold_positive(gradient_step(X, mu, G), a, out=G)


def _compiled_step(X: np.ndarray, mu: Any, G: np.ndarray, a: Any, D: np.ndarray | None,
                   beta: float) -> np.ndarray:
    """:func:`threshold_step`'s compiled pass (X, G and D C-order, of G's dtype)."""
    k = G.shape[1]
    kernels = _kernels()
    step = (kernels.threshold_step_complex if G.dtype.kind == "c"
            else kernels.threshold_step_real)
    step(X.reshape(-1), None if D is None else D.reshape(-1), float(beta),
         _per_column(mu, k), G.reshape(-1), _per_column(a, k))
    return G


def scan_columns(X: np.ndarray, rows: np.ndarray, values: np.ndarray, cols: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per column of an (n, k) X of the :func:`fused_layout`, in one pass: its number of
    nonzeros (k,), its l1 norm (k,) and its squared distance to each reference (r, k).

    The r references are given on ``rows`` (sorted int64, the union of their supports)
    as ``values`` (len(rows), r, kv), complex for complex X: reference ``i``'s value at
    ``rows[u]`` for column j is ``values[u, i, cols[j]]`` (``cols`` (k,) int64: the
    column of ``values`` each column of X is measured against).
    """
    count, l1, err2 = scan_block(X[None], rows, values, cols)
    return count[0], l1[0], err2[0]


def scan_block(B: np.ndarray, rows: np.ndarray, values: np.ndarray, cols: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`scan_columns` of every row ``B[t]`` (n, k) of a C-order block (b, n, k), in
    one call: nonzeros (b, k), l1 norms (b, k), squared distances (b, r, k); each row's
    numbers those of :func:`scan_columns` on it alone."""
    b, _, k = B.shape
    count = np.zeros((b, k), dtype=np.int64)
    l1 = np.zeros((b, k))
    err2 = np.zeros((b, values.shape[1], k))
    V, width = _as_floats(B)
    _kernels().scan(V, width, b, k, rows, values, cols, count, l1, err2)
    return count, l1, err2


def scan_held_columns(X: np.ndarray, held: list[np.ndarray], rows: np.ndarray,
                      values: np.ndarray, cols: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`scan_columns` of an X of the :func:`fused_layout` whose column j is zero off
    the sorted rows ``held[j]`` (int64): the same numbers from those rows and the
    references' alone, summed in another order (the last bits of the sums differ), at
    the cost of the rows instead of a pass over n."""
    k = X.shape[1]
    count = np.zeros(k, dtype=np.int64)
    l1 = np.zeros(k)
    err2 = np.zeros((values.shape[1], k))
    V, width = _as_floats(X)
    kernel = _kernels().scan_held
    column = np.zeros(values.shape[1])
    for j in range(k):
        column[:] = 0.0
        count[j], l1[j] = kernel(V, width, k, j, held[j], rows, values, int(cols[j]), column)
        err2[:, j] = column
    return count, l1, err2


def rows_above_outside(G: np.ndarray, j: int, skip: np.ndarray, thr: float
                       ) -> tuple[np.ndarray, float]:
    """The rows i not in ``skip`` (sorted int64) with ``|G[i, j]| > thr``, ascending, of an
    (n, k) G that :func:`takes_fused`, and the largest ``|G[i, j]|`` of the other rows off
    ``skip`` (complex: by the squared modulus, to an ulp): the support rule's look-ahead,
    which numpy spends a reduction and, when some row is found, three more passes on.
    One pass when none is, two when some are."""
    V, width = _as_floats(G)
    limit = float(thr) if width == 1 else float(thr) * float(thr)  # sizes: |g| or |g|^2
    rows, below = _kernels().rows_above_outside(V, width, G.shape[1], j, skip, limit)
    return rows, float(below) if width == 1 else math.sqrt(below)


def above_outside(G: np.ndarray, j: int, skip: np.ndarray, thr: float) -> bool | None:
    """Whether some ``|G[i, j]| > thr`` for a row i not in ``skip`` (sorted int64), G of the
    :func:`fused_layout`: the answer of numpy's moduli, from one compiled pass and no
    temporary. Complex G is compared by its squared moduli with a band of round-off
    around ``thr^2`` (``_kernels.SQUARED_BAND``, the compiled step's); None when the
    largest of them falls in it, or ``thr^2`` is too small or large for the band to hold
    (the caller then asks numpy's moduli)."""
    V, width = _as_floats(G)
    kernels = _kernels()
    if width == 1:  # |g| of a real entry is exact
        rows, _ = kernels.rows_above_outside(V, 1, G.shape[1], j, skip, float(thr))
        return bool(rows.size)
    square = float(thr) * float(thr)
    if not kernels.SQUARE_MIN < square < kernels.SQUARE_MAX:
        return None
    band = kernels.SQUARED_BAND
    rows, below = kernels.rows_above_outside(V, 2, G.shape[1], j, skip, square * (1.0 + band))
    if rows.size:
        return True
    return False if below <= square * (1.0 - band) else None


@functools.cache
def warm_up() -> None:
    """Load every compiled loop, once a process: numba's import and its cached machine
    code take a noticeable time in a new process, which the first timed iteration of the
    process would otherwise pay (on a small problem, many times its batch's own time).
    Called before a clock starts: :class:`.batch.TauBatch` and the runner's batches."""
    small_route()  # the step, real and complex, with and without momentum
    skip = np.empty(0, dtype=np.int64)
    for dtype in _DTYPES:
        X = np.zeros((4, 1), dtype=dtype)
        X[1, 0] = 1.0
        rows = np.array([1], dtype=np.int64)
        values = np.ones((1, 1, 1), dtype=dtype)
        cols = np.zeros(1, dtype=np.int64)
        scan_block(X[None], rows, values, cols)
        scan_held_columns(X, [rows], rows, values, cols)
        rows_above_outside(X, 0, skip, 0.5)
        above_outside(X, 0, skip, 0.5)
