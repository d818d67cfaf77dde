"""Bernoulli (Rademacher) random matrix: entries +-1/sqrt(m), so every column has unit norm."""

from __future__ import annotations

import numpy as np

from ..problem import Problem
from ._common import assemble, streams
from ._signal import check_sizes, sparse_signal

NAME = "bernoulli"


def make(
    *,
    seed: int = 0,
    beta: float = 0.0,
    m: int = 100,
    n: int = 400,
    k: int = 10,
    signal: str = "gaussian",
) -> Problem:
    """Entries i.i.d. uniform on ``{-1/sqrt(m), +1/sqrt(m)}``; a k-sparse planted signal.

    The columns have unit norm by construction, so there is no ``normalize``. For small m
    two columns can coincide up to sign (probability about ``n^2 2^-m``), which makes the
    BP solution non-unique on them; the truth module detects that, the family does not.
    """
    check_sizes(m, n, k)
    rng_a, rng_x, rng_e = streams(seed)
    A = rng_a.choice(np.array([-1.0, 1.0]), size=(m, n)) / np.sqrt(m)
    x = sparse_signal(rng_x, n, k, signal)
    params = dict(m=m, n=n, k=k, signal=signal)
    return assemble(A, x, beta=beta, noise_rng=rng_e,
                    meta=dict(family=NAME, params=params, seed=int(seed)))
