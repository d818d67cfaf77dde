"""The measures of a history row: distances to the references, l1 norms and nonzero counts
of (n, k) iterates, one row at a time or a deferred block (b, n, k) of rows.

Each function forms its numbers the way the row-by-row route does (the same reductions on
the same contiguous data), so a block's values are those of its rows measured one by one,
bit for bit (:mod:`.history`, Deferred rows).
"""

from __future__ import annotations

import numpy as np

from .norms import column_norms

__all__ = ["relative_errors", "sparse_support", "count_columns", "dense_l1", "block_norms",
           "block_errors", "ScanReferences"]

#: A recorder's reference: (name, field row in the value block, array, norms per column,
#: its rows when sparse).
Reference = tuple[str, int, np.ndarray, np.ndarray, np.ndarray | None]


def relative_errors(X: np.ndarray, ref: np.ndarray, ref_norm: np.ndarray,
                    support: np.ndarray | None = None) -> np.ndarray:
    """``||X[:, j] - ref_j|| / ||ref_j||`` per column (``||X[:, j]||`` where ``ref_j = 0``).

    ``ref`` is (n,) (one reference for every column) or (n, k); ``ref_norm`` is (k,) or
    a scalar, with 1 in place of a zero norm.

    ``support``, the rows where ``ref`` is nonzero (:func:`sparse_support`), lets a
    writeable C-order X be used in place: its rows there are replaced by ``X - ref``
    (the same subtraction), the norms taken, and the rows put back. Off the support
    ``X - ref`` is X itself, so the norms are those of ``X - ref`` bit for bit, without
    an (n, k) temporary: for a sparse x_true at n = 10^6 the subtraction costs as much
    as the norm.
    """
    if support is not None and X.flags.c_contiguous and X.flags.writeable:
        saved = X[support]
        X[support] = saved - (ref[support] if ref.ndim == 2 else ref[support][:, None])
        try:
            return column_norms(X) / ref_norm
        finally:
            X[support] = saved
    return column_norms(X - (ref if ref.ndim == 2 else ref[:, None])) / ref_norm


def sparse_support(ref: np.ndarray) -> np.ndarray | None:
    """The rows where ``ref`` ((n,) or (n, k)) has a nonzero, when they are at most
    1/16 of the rows (worth :func:`relative_errors`' in-place route), else None."""
    rows = np.flatnonzero(ref if ref.ndim == 1 else np.any(ref != 0, axis=1))
    return rows if rows.size * 16 <= ref.shape[0] else None


def count_columns(mask: np.ndarray) -> np.ndarray:
    """The True entries of every column of a boolean (n, k) ``mask``.

    Column by column: ``count_nonzero(mask, axis=0)`` is a casting sum along the strided
    axis, ten times slower from a few thousand rows on than k counts of a column each.
    """
    return np.asarray([np.count_nonzero(column) for column in mask.T])


def dense_l1(absolute: np.ndarray) -> np.ndarray:
    """``sum_i absolute[i, j]`` for every column of an (n, k) array of moduli."""
    # einsum: the same sequential sums as sum(axis=0) over a C-order (n, k) array,
    # faster; one column keeps sum's pairwise summation
    if absolute.shape[1] == 1:
        return absolute.sum(axis=0)  # type: ignore[no-any-return]
    return np.einsum("ij->j", absolute)


def block_norms(B: np.ndarray) -> np.ndarray:
    """:func:`.norms.column_norms` of every row ``B[u]`` (n, k) of a block, (b, k); one
    column: the BLAS dot product of the contiguous vector, as column_norms takes it."""
    if B.shape[2] == 1:
        return np.sqrt([np.vdot(d, d).real for d in B[:, :, 0]])[:, None]
    return np.stack([column_norms(d) for d in B])


class ScanReferences:
    """The references of a :class:`.history.Recorder` as :func:`.fused.scan_columns` takes
    them: the union of their supports (``rows``) and their values there, one slice per
    distinct array (``index``: ``id(array)`` -> slice), of the iterate's dtype
    (:meth:`of`)."""

    @classmethod
    def of(cls, refs: list[Reference], dtype: np.dtype, k: int) -> ScanReferences | None:
        """The references for an iterate of ``dtype``; None when it cannot be measured this
        way (a complex reference against a real iterate)."""
        if dtype.kind != "c" and any(arr.dtype.kind == "c" for _, _, arr, _, _ in refs):
            return None
        return cls(refs, dtype, k)

    def __init__(self, refs: list[Reference], dtype: np.dtype, k: int) -> None:
        arrays = list({id(arr): arr for _, _, arr, _, _ in refs}.values())
        self.index = {id(arr): i for i, arr in enumerate(arrays)}
        width = k if any(arr.ndim == 2 for arr in arrays) else 1
        self.all_cols = np.arange(k) if width > 1 else np.zeros(k, dtype=np.int64)
        masks = [arr != 0 if arr.ndim == 1 else np.any(arr != 0, axis=1) for arr in arrays]
        self.rows = np.flatnonzero(np.logical_or.reduce(masks)) if masks else np.empty(
            0, dtype=np.int64)
        values = np.zeros((self.rows.size, len(arrays), width), dtype=dtype)
        for i, arr in enumerate(arrays):
            values[:, i, :] = arr[self.rows] if arr.ndim == 2 else arr[self.rows][:, None]
        self.values = values


def block_errors(B: np.ndarray, ref: np.ndarray, support: np.ndarray | None) -> np.ndarray:
    """``||B[u, :, j] - ref[:, j]||`` (b, k) of a deferred block (b, n, k) and a reference
    (n, 1) or (n, k), each row's norms as :func:`relative_errors` forms them; on a sparse
    reference's ``support`` the difference is formed there only, in B, and undone."""
    if support is None:
        return block_norms(B - ref)
    saved = B[:, support]
    B[:, support] = saved - ref[support]
    try:
        return block_norms(B)
    finally:
        B[:, support] = saved
