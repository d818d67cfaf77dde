"""What every family shares: seeded random streams, the paper's noise model, assembly."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..problem import Problem

__all__ = ["streams", "add_noise", "assemble", "is_real"]


def is_real(v: object) -> bool:
    """A finite int or float, not a bool: what a numeric family parameter must be."""
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


def streams(seed: int) -> tuple[np.random.Generator, np.random.Generator, np.random.Generator]:
    """Three independent generators from one seed: (matrix, signal, noise).

    Separate streams keep A and x_true identical across noise levels beta for the
    same seed, so a sweep over beta varies only the noise.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        from ..errors import InvalidParameter

        raise InvalidParameter(f"seed must be a non-negative integer, got {seed!r}")
    children = np.random.SeedSequence(int(seed)).spawn(3)
    return tuple(np.random.default_rng(c) for c in children)  # type: ignore[return-value]


def add_noise(
    b: np.ndarray, beta: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """``y = b + e`` with e Gaussian of standard deviation ``beta * ||b|| / sqrt(m)``.

    The paper's definition (section 3). For complex b, e is circular complex Gaussian
    with ``E|e_i|^2 = sd^2`` (real and imaginary parts each of variance sd^2 / 2).
    beta = 0 gives e = 0 exactly.
    """
    if not np.isfinite(beta) or beta < 0:
        from ..errors import InvalidParameter

        raise InvalidParameter(f"beta (noise level) must be >= 0, got {beta!r}")
    m = b.shape[0]
    sd = beta * float(np.linalg.norm(b)) / np.sqrt(m)
    if np.iscomplexobj(b):
        e = sd * (rng.standard_normal(m) + 1j * rng.standard_normal(m)) / np.sqrt(2.0)
    else:
        e = sd * rng.standard_normal(m)
    if beta == 0:
        e = np.zeros_like(b)
    return b + e, e


def assemble(
    A: Any,
    x_true: np.ndarray | None,
    *,
    beta: float,
    noise_rng: np.random.Generator,
    meta: dict[str, Any],
    b: np.ndarray | None = None,
) -> Problem:
    """Build the Problem ``y = b + e``, ``b = A x_true`` unless given (then x_true may be None)."""
    if b is None:
        b = A @ x_true if isinstance(A, np.ndarray) else A.matvec(x_true)
    y, e = add_noise(np.asarray(b), beta, noise_rng)
    return Problem(A, y, x_true=x_true, b=b, noise=e, meta={**meta, "beta": float(beta)})
