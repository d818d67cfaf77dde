"""Planted k-sparse signals, shared by the random-matrix families."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidParameter

__all__ = ["SIGNALS", "sparse_signal", "check_sizes"]

SIGNALS = ("gaussian", "sign", "uniform")


def check_sizes(m: int, n: int, k: int) -> None:
    for name, v in (("m", m), ("n", n), ("k", k)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise InvalidParameter(f"{name} must be a positive integer, got {v!r}")
    if m >= n:
        raise InvalidParameter(f"need m < n for basis pursuit, got m={m}, n={n}")
    if k > m:
        raise InvalidParameter(f"need k <= m nonzeros, got k={k}, m={m}")


def sparse_signal(
    rng: np.random.Generator, n: int, k: int, signal: str, *, complex_: bool = False
) -> np.ndarray:
    """A k-sparse vector on a uniformly random support.

    ``gaussian``: standard normal values; ``sign``: +-1 (unit modulus, random phase when
    complex); ``uniform``: magnitudes uniform in [1, 10] with random signs/phases.
    """
    if signal not in SIGNALS:
        raise InvalidParameter(f"signal must be one of {', '.join(SIGNALS)}, got {signal!r}")
    support = np.sort(rng.choice(n, size=k, replace=False))
    if signal == "gaussian":
        vals = rng.standard_normal(k)
        if complex_:
            vals = (vals + 1j * rng.standard_normal(k)) / np.sqrt(2.0)
    else:
        mag = np.ones(k) if signal == "sign" else rng.uniform(1.0, 10.0, k)
        if complex_:
            vals = mag * np.exp(2j * np.pi * rng.random(k))
        else:
            vals = mag * rng.choice([-1.0, 1.0], size=k)
    x = np.zeros(n, dtype=np.complex128 if complex_ else np.float64)
    x[support] = vals
    return x
