"""What every family shares: seeded random streams, the paper's noise model, assembly."""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from ..problem import Problem

__all__ = ["streams", "add_noise", "assemble", "is_real", "dense_matrix_bytes",
           "available_memory", "check_dense_fits", "MATRIX_FREE"]

#: The families that build a dense m x n matrix (``certified`` and ``certified_lasso``
#: unless ``matrix = "partial_dct"``), and the matrix-free ones that serve any size.
_DENSE_FAMILIES = ("gaussian", "bernoulli", "certified", "certified_lasso")
MATRIX_FREE = ('partial_dct; certified and certified_lasso with matrix = "partial_dct"; '
               "sparco (its operators)")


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


def dense_matrix_bytes(family: str, params: dict[str, Any]) -> int | None:
    """The bytes of the dense matrix ``family`` builds with ``params`` (None: no dense one)."""
    if family not in _DENSE_FAMILIES or params.get("matrix", "gaussian") == "partial_dct":
        return None
    m, n = params.get("m"), params.get("n")
    if isinstance(m, bool) or isinstance(n, bool) or not isinstance(m, int) \
            or not isinstance(n, int) or m < 1 or n < 1:
        return None  # the family's own check names the bad size
    return m * n * (16 if params.get("complex") else 8)


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (Linux ``MemAvailable``, else the free
    physical pages), None where the system does not say."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, OSError, ValueError):
        return None


def _size(nbytes: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if nbytes < 1024 or unit == "TiB":
            return f"{nbytes:.3g} {unit}" if unit != "B" else f"{int(nbytes)} B"
        nbytes /= 1024
    raise AssertionError  # the loop returns at TiB


def check_dense_fits(family: str, params: dict[str, Any]) -> None:
    """Refuse, in one line, a dense matrix that cannot be built in this machine's memory.

    Building one takes about twice its size (the matrix and a temporary of its size:
    the draw, the column norms), so a matrix is refused when twice its bytes exceed the
    memory available; the message names the size and the matrix-free families.
    """
    need = dense_matrix_bytes(family, params)
    if need is None:
        return
    avail = available_memory()
    if avail is None or 2 * need <= avail:
        return
    from ..errors import InvalidParameter

    kind = "complex128" if params.get("complex") else "float64"
    raise InvalidParameter(
        f"family {family!r} with m = {params['m']}, n = {params['n']} needs {_size(need)} for "
        f"its dense {kind} matrix (about twice that while building it), more than the "
        f"{_size(avail)} of memory available; the matrix-free families serve that size: "
        f"{MATRIX_FREE}"
    )
