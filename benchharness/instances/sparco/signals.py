"""The signals of Sparco's problems, and the MATLAB arithmetic they are defined with.

``blocks(n)`` is WaveLab's ``MakeSignal('Blocks', n)`` (Donoho and Johnstone), which
Sparco takes from the Rice Wavelet Toolbox's ``makesig``: on ``t = (1:n)/n``,
``sum_j (1 + sign(t - pos_j)) * hgt_j / 2``. Where ``t`` falls exactly on a jump
(``t = 0.25`` when 4 divides n) ``sign`` is 0 and the value is half the step, as in
MATLAB.
"""

from __future__ import annotations

import numpy as np

__all__ = ["blocks", "matlab_round", "matlab_linspace", "unit_grid"]

_BLOCKS_POS = np.array([0.1, 0.13, 0.15, 0.23, 0.25, 0.40, 0.44, 0.65, 0.76, 0.78, 0.81])
_BLOCKS_HGT = np.array([4, -5, 3, -4, 5, -4.2, 2.1, 4.3, -3.1, 2.1, -4.2])


def unit_grid(n: int) -> np.ndarray:
    """MATLAB's ``(1:n) / n``."""
    return np.arange(1, n + 1) / n


def blocks(n: int) -> np.ndarray:
    """WaveLab's Blocks signal of length n."""
    t = unit_grid(n)
    y = np.zeros(n)
    for pos, hgt in zip(_BLOCKS_POS, _BLOCKS_HGT, strict=True):
        y = y + (1 + np.sign(t - pos)) * (hgt / 2)
    return y


def matlab_round(v: np.ndarray | float) -> np.ndarray:
    """MATLAB's ``round``: halves away from zero (numpy rounds them to even)."""
    v = np.asarray(v, dtype=np.float64)
    return np.sign(v) * np.floor(np.abs(v) + 0.5)


def matlab_linspace(a: float, b: float, n: int) -> np.ndarray:
    """MATLAB's ``linspace(a, b, n)``: ``a + (0:n-1) * (b - a) / (n - 1)`` with the last
    point exactly b; ``linspace(a, b, 1)`` is ``b`` (numpy's is ``a``)."""
    if n < 1:
        return np.zeros(0)
    if n == 1:
        return np.array([float(b)])
    y = a + (np.arange(n) * (b - a)) / (n - 1)
    y[-1] = b
    return y
