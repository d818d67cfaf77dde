"""Gaussian random matrix (real or complex), optionally with unit-norm columns."""

from __future__ import annotations

import numpy as np

from ..problem import Problem
from ._common import assemble, streams
from ._signal import check_sizes, sparse_signal

NAME = "gaussian"


def make(
    *,
    seed: int = 0,
    beta: float = 0.0,
    m: int = 100,
    n: int = 400,
    k: int = 10,
    normalize: bool = True,
    signal: str = "gaussian",
    complex: bool = False,
) -> Problem:
    """Entries i.i.d. N(0, 1/m) (circular complex when ``complex``).

    ``normalize`` rescales every column to unit norm (on by default), the usual
    convention of compressed-sensing test sets.
    """
    check_sizes(m, n, k)
    rng_a, rng_x, rng_e = streams(seed)
    A = rng_a.standard_normal((m, n))
    if complex:
        A = (A + 1j * rng_a.standard_normal((m, n))) / np.sqrt(2.0)
    A /= np.sqrt(m)
    if normalize:
        A /= np.linalg.norm(A, axis=0)
    x = sparse_signal(rng_x, n, k, signal, complex_=complex)
    params = dict(m=m, n=n, k=k, normalize=normalize, signal=signal, complex=complex)
    return assemble(A, x, beta=beta, noise_rng=rng_e,
                    meta=dict(family=NAME, params=params, seed=int(seed)))
