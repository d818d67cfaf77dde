"""Soft thresholding, the proximal map of ``a ||.||_1``, for real and complex entries, and
the gradient step it follows."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["expand_thresholds", "gradient_step", "soft_threshold", "soft_threshold_positive"]


def gradient_step(X: np.ndarray, h: Any, G: np.ndarray) -> np.ndarray:
    """``X + h G`` in G's buffer (G is used up): the argument of the threshold."""
    G *= h
    G += X
    return G


def expand_thresholds(a: np.ndarray, rows: int) -> np.ndarray:
    """The per-column thresholds ``a`` (k,) as a C-order (rows, k) matrix, column j all ``a[j]``.

    Made once per batch for the soft thresholding of every iteration (and subset with
    the iterate when columns leave). Broadcasting a (k,) vector along the rows of a
    C-order (n, k) array makes numpy run one k-long inner loop per row, where full
    arrays give one flat loop, measurably faster on small batches. A single column
    broadcasts as fast (the loop is flat either way), so k = 1 keeps its (1,) vector:
    subset the result as ``thresholds[..., keep]``.
    """
    a = np.asarray(a, dtype=float)
    if a.size == 1:
        return a
    return np.ascontiguousarray(np.broadcast_to(a, (rows, a.size)))


def soft_threshold(v: np.ndarray, a: float | np.ndarray, *,
                   out: np.ndarray | None = None) -> np.ndarray:
    """``eta_a(v) = v / |v| * max(|v| - a, 0)``, entry by entry; ``eta_a(0) = 0``.

    Parameters
    ----------
    v : ndarray, real or complex, of shape (n,) or (n, k)
    a : float or ndarray of shape (k,) or (n, k)
        Thresholds, ``a >= 0``; an array gives column j of ``v`` its own ``a[j]``
        (a batch of taus). The (n, k) form of :func:`expand_thresholds` is faster for
        k > 1.
    out : ndarray, optional
        Where to write the result (v's shape and dtype); may be ``v`` itself (the
        batched methods turn their gradient step into the next iterate in place).

    Returns
    -------
    ndarray
        ``out``, or a new array of v's shape and dtype. Entries with ``|v_i| <= a`` are
        exactly 0.

    Notes
    -----
    For real v this is the paper's eq. (thresholding) [1]_, computed as
    ``v - clip(v, -a, a)``. For complex v it shrinks the modulus by ``a`` and
    keeps the phase: ``eta_a(v) = v * max(1 - a / |v|, 0)``, the real factor formed in
    place (four passes, where forming ``(|v| - a) / |v|`` under a mask takes more). At
    ``v = 0`` the factor is ``max(-inf, 0) = 0`` (or ``fmax(NaN, 0) = 0`` when ``a = 0``):
    0 comes back, without a warning; ``a = 0`` returns v unchanged. Either way
    ``eta_a`` is the proximal map of ``a ||x||_1`` with ``||x||_1 = sum |x_i|`` (moduli
    for complex x).

    References
    ----------
    .. [1] M. Moscoso, A. Novikov, G. Papanicolaou, L. Ryzhik, "A differential equations
       approach to l1-minimization with applications to array imaging", Inverse
       Problems 28 (2012), eqs. (ista) and (thresholding).
    """
    v = np.asarray(v)
    if np.iscomplexobj(v):
        factor = np.abs(v)
        with np.errstate(divide="ignore", invalid="ignore"):
            np.divide(a, factor, out=factor)  # a / |v|: inf where v = 0 (NaN if a = 0 too)
        np.subtract(1.0, factor, out=factor)
        np.fmax(factor, 0.0, out=factor)  # fmax drops the NaN of 0 / 0: eta_0(0) = 0
        return np.multiply(v, factor, out=out)
    return _soft_threshold_real(v, a, out)


def soft_threshold_positive(v: np.ndarray, a: float | np.ndarray, *,
                            out: np.ndarray | None = None) -> np.ndarray:
    """:func:`soft_threshold` for thresholds ``a > 0`` everywhere: the same values, faster.

    What the batched methods call, every iteration (their ``h tau`` is positive: tau is
    checked). For complex v it forms the factor as ``1 - a / max(|v|, a)``: where
    ``|v| > a`` that is soft_threshold's ``1 - a / |v|``, bit for bit, and where
    ``|v| <= a`` it is ``1 - a / a = 0`` exactly, as soft_threshold's
    ``max(1 - a / |v|, 0)``. The denominator is never 0, so neither the ``errstate``
    against the warning of ``a / 0`` nor the ``fmax`` is needed (inside an iteration
    every numpy call finds the caches cold after the products). With ``a = 0``
    somewhere it would return NaN for ``v = 0`` there: use :func:`soft_threshold`.
    """
    v = np.asarray(v)
    if v.dtype.kind != "c":  # np.iscomplexobj's answer without its Python call
        return _soft_threshold_real(v, a, out)
    factor = np.abs(v)
    np.maximum(factor, a, out=factor)
    np.divide(a, factor, out=factor)
    np.subtract(1.0, factor, out=factor)
    return np.multiply(v, factor, out=out)


def _soft_threshold_real(v: np.ndarray, a: float | np.ndarray,
                         out: np.ndarray | None) -> np.ndarray:
    """``v - clip(v, -a, a)`` (two passes); ``out`` may be v (the clipped copy is a
    temporary of its own)."""
    return np.subtract(v, np.clip(v, np.negative(a), a), out=out)
