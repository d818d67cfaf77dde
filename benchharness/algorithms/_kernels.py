"""The compiled loops of :mod:`.fused` (numba), imported on the first large iterate.

Arrays come flat, in C order: entry ``p = i k + j`` is row i of column j of an (n, k)
array. Each loop runs column by column (the thresholds are per column), so a single
column is one contiguous pass.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["threshold_step_real", "threshold_step_complex", "modulus", "scan", "scan_held",
           "rows_above_outside", "ROWS_KEPT", "SQUARED_BAND", "SQUARE_MIN", "SQUARE_MAX"]


@njit(inline="always")
def _soft_real(v: float, a: float) -> float:
    # v - clip(v, -a, a), as the numpy route computes it: v - a, v + a or v - v (+0.0,
    # NaN for NaN), bit for bit; branch-free, so the loop vectorizes
    return v - min(max(v, -a), a)


@njit(cache=True, nogil=True, error_model="numpy")
def threshold_step_real(X, D, beta, mu, G, a):  # type: ignore[no-untyped-def]
    """``G <- eta_a(X + mu G)``, or ``eta_a((D beta + X) + mu G)`` with D (FISTA's
    extrapolated point), real; mu and a (k,). The products and sums in the numpy
    route's order and rounding (no fused multiply-add: numba's default)."""
    k = mu.size
    n = G.size // k
    for j in range(k):
        m = mu[j]
        t = a[j]
        if D is None:
            for i in range(n):
                p = i * k + j
                G[p] = _soft_real(G[p] * m + X[p], t)
        else:
            for i in range(n):
                p = i * k + j
                G[p] = _soft_real(G[p] * m + (D[p] * beta + X[p]), t)


# Not inlined by numba: its multiply-add must stay fused (fastmath "contract") without
# the caller's arithmetic being contracted too; LLVM inlines it with its own flags.
@njit(fastmath={"contract"}, inline="never")
def modulus(re: float, im: float) -> float:
    """``|re + i im|`` as numpy's complex absolute forms it (its SIMD loop, after glibc's
    hypot): ``larger * sqrt(ratio^2 + 1)`` with ``ratio = smaller / larger`` (0 when
    larger is 0 or smaller inf), ``ratio^2 + 1`` a fused multiply-add where the machine
    has one, as numpy's. Numba's ``abs`` of a complex, libm's hypot, differs by an ulp for
    about one entry in three; :func:`.fused.small_route` checks the agreement once."""
    re = abs(re)
    im = abs(im)
    if re == np.inf or im == np.inf:  # inf + i nan is inf, as numpy's
        return np.inf
    if re != re or im != im:
        return np.nan
    larger = max(re, im)
    smaller = min(re, im)
    ratio = smaller / larger if larger != 0.0 and smaller != np.inf else 0.0
    return math.sqrt(ratio * ratio + 1.0) * larger


@njit(inline="always")
def _times(v: complex, s: float) -> complex:
    # v * s as numpy multiplies a complex array by a real number, (s + 0i) a complex
    # factor: the zero parts decide the sign of a zero result (and give NaN for inf 0)
    return complex(v.real * s - v.imag * 0.0, v.real * 0.0 + v.imag * s)


#: Relative band of round-off around a squared threshold ``a^2``, where a squared modulus
#: ``re^2 + im^2`` does not decide ``|v|`` against ``a`` (:func:`_soft_complex`,
#: :func:`.fused.above_outside`): far wider than the few ulps by which it and the square
#: of numpy's modulus differ.
SQUARED_BAND = 1e-9

#: The squared thresholds for which that band holds: beyond, the squares of the entries
#: may under- or overflow.
SQUARE_MIN, SQUARE_MAX = 1e-290, 1e290


@njit(inline="always")
def _below(a: float) -> float:
    # the squared moduli certainly below a^2, or -1 (none) where a^2 leaves the normal
    # range and the band could not hold
    square = a * a
    return square * (1.0 - SQUARED_BAND) if SQUARE_MIN < square < SQUARE_MAX else -1.0


@njit(inline="always")
def _soft_complex(v: complex, a: float, below: float) -> complex:
    # v (1 - a / max(|v|, a)), as soft_threshold_positive: the factor 0 exactly for
    # |v| <= a. An entry whose squared modulus is below ``below`` has |v| < a for numpy's
    # modulus too, so its factor is 1 - a / a = +0 exactly: no division, no square root
    # for the many entries a sparse iterate thresholds away (NaN and inf fail the test
    # and take the full formula)
    if v.real * v.real + v.imag * v.imag < below:
        return _times(v, 0.0)
    return _times(v, 1.0 - a / max(modulus(v.real, v.imag), a))


@njit(cache=True, nogil=True, error_model="numpy")
def threshold_step_complex(X, D, beta, mu, G, a):  # type: ignore[no-untyped-def]
    """:func:`threshold_step_real` for complex X, G (and D). Two passes over a column,
    the gradient step (which vectorizes) and the threshold (which branches): half the
    time of one pass over both on the paper's 100 x 1681 imaging iterate, the same
    values."""
    k = mu.size
    n = G.size // k
    for j in range(k):
        m = mu[j]
        t = a[j]
        below = _below(t)
        if D is None:
            for i in range(n):
                p = i * k + j
                G[p] = _times(G[p], m) + X[p]
        else:
            for i in range(n):
                p = i * k + j
                G[p] = _times(G[p], m) + (_times(D[p], beta) + X[p])
        for i in range(n):
            p = i * k + j
            G[p] = _soft_complex(G[p], t, below)


@njit(inline="always")
def _parts(V, q, width):  # type: ignore[no-untyped-def]
    """Entry q of a flat array seen as floats V: ``width`` 1 for real data (its value and
    0), 2 for complex (its real and imaginary parts, interleaved)."""
    if width == 1:
        return V[q], 0.0
    return V[2 * q], V[2 * q + 1]


@njit(inline="always")
def _size(V, q, width):  # type: ignore[no-untyped-def]
    """``|x|`` of a real entry q, ``|x|^2`` of a complex one (no square root in a loop)."""
    if width == 1:
        return abs(V[q])
    return V[2 * q] * V[2 * q] + V[2 * q + 1] * V[2 * q + 1]


# The scan sums in an order of its own (reassociation lets the sums vectorize): the
# same terms as numpy's pairwise sums, rounded differently at the last bits.
@njit(cache=True, nogil=True, fastmath={"reassoc"})
def scan(V, width, b, k, rows, vals, cols, count, l1, err2):  # type: ignore[no-untyped-def]
    """Per column j of each of b (n, k) arrays X_t given one after the other as floats V
    (:func:`_parts`; b = 1: one iterate, more: a block of history rows): the nonzeros
    ``count[t, j]``, ``l1[t, j] = ||x||_1`` and, for every reference r,
    ``err2[t, r, j] = ||x - ref_r||^2``.

    The references are given on ``rows`` (sorted, the union of their supports) by
    ``vals[u, r, cols[j]]``, their value at ``rows[u]``: off those rows ``x - ref_r`` is
    x itself, so every reference shares one sum of squares there, and the rows add
    ``|x_i - ref_r,i|^2`` each, the exact terms of the norm, none cancelled. A complex
    entry's zero test is one of two floats, and its modulus (numpy's, :func:`modulus`:
    the terms of numpy's l1 norm, half the time of libm's hypot) is taken only for the
    nonzeros. Each X_t is summed as one alone would be.
    """
    n = V.size // (width * k * b)
    nref = vals.shape[1]
    for t in range(b):
        base = t * n * k
        for j in range(k):
            c = 0
            s1 = 0.0
            s2 = 0.0
            start = 0
            for u in range(rows.size + 1):
                stop = rows[u] if u < rows.size else n
                for i in range(start, stop):
                    re, im = _parts(V, base + i * k + j, width)
                    if re != 0 or im != 0:
                        c += 1
                        s1 += abs(re) if width == 1 else modulus(re, im)
                        s2 += re * re + im * im
                if u < rows.size:
                    re, im = _parts(V, base + stop * k + j, width)
                    if re != 0 or im != 0:
                        c += 1
                        s1 += abs(re) if width == 1 else modulus(re, im)
                    for r in range(nref):
                        d = complex(re, im) - vals[u, r, cols[j]]
                        err2[t, r, j] += d.real * d.real + d.imag * d.imag
                    start = stop + 1
            count[t, j] = c
            l1[t, j] = s1
            for r in range(nref):
                err2[t, r, j] += s2


@njit(cache=True, nogil=True)
def scan_held(V, width, k, j, held, rows, vals, col, err2):  # type: ignore[no-untyped-def]
    """:func:`scan` of column j of one (n, k) X given as floats V whose nonzeros all lie
    on the sorted rows ``held`` (off them and off the references' sorted ``rows``, x is
    0): the same terms, on those rows only, summed in order. Returns the nonzeros and
    ``||x||_1``; adds ``||x - ref_r||^2`` to ``err2[r]``. The references' rows are read
    from V whether held or not, so their terms are X's own."""
    nref = vals.shape[1]
    c = 0
    s1 = 0.0
    s2 = 0.0  # |x_i|^2 off the references' rows, shared by every reference
    h = 0
    u = 0
    while h < held.size or u < rows.size:
        if u < rows.size and (h == held.size or rows[u] <= held[h]):
            i = rows[u]
            u += 1
            if h < held.size and held[h] == i:
                h += 1
            re, im = _parts(V, i * k + j, width)
            if re != 0 or im != 0:
                c += 1
                s1 += abs(re) if width == 1 else modulus(re, im)
            for r in range(nref):
                d = complex(re, im) - vals[u - 1, r, col]
                err2[r] += d.real * d.real + d.imag * d.imag
        else:
            re, im = _parts(V, held[h] * k + j, width)
            h += 1
            if re != 0 or im != 0:
                c += 1
                s1 += abs(re) if width == 1 else modulus(re, im)
                s2 += re * re + im * im
    for r in range(nref):
        err2[r] += s2
    return c, s1


#: Rows above the limit that :func:`rows_above_outside` keeps from its first pass: more,
#: and a second pass fills them in.
ROWS_KEPT = 1024


@njit(cache=True, nogil=True)
def rows_above_outside(V, width, k, j, skip, limit):  # type: ignore[no-untyped-def]
    """The rows i not in ``skip`` (sorted) of column j of an (n, k) G given as floats V
    whose :func:`_size` is above ``limit`` (``thr`` for real G, ``thr^2`` for complex),
    ascending: the coordinates a look-ahead brings into E; and the largest size of the
    other rows off ``skip`` (0 when none). One pass counts them, keeps the first
    :data:`ROWS_KEPT` and takes that largest size; a second fills the rows in only when
    there are more (the pass reads G from memory at 10^5 unknowns and more, where the
    look-ahead finds rows near tau at most iterations of a start-up)."""
    n = V.size // (width * k)
    found = 0
    below = 0.0
    kept = np.empty(ROWS_KEPT, dtype=np.int64)
    start = 0
    for u in range(skip.size + 1):
        stop = skip[u] if u < skip.size else n
        for i in range(start, stop):
            size = _size(V, i * k + j, width)
            above = size > limit
            if above and found < ROWS_KEPT:
                kept[found] = i
            found += above
            below = max(below, size if size <= limit else 0.0)
        start = stop + 1
    if found <= ROWS_KEPT:
        return kept[:found].copy(), below
    out = np.empty(found, dtype=np.int64)
    found = 0
    start = 0
    for u in range(skip.size + 1):
        stop = skip[u] if u < skip.size else n
        for i in range(start, stop):
            if _size(V, i * k + j, width) > limit:
                out[found] = i
                found += 1
        start = stop + 1
    return out, below
