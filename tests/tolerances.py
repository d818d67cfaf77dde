"""The one tolerance table of the test suite, and the relative distance it is read with.

Every folder's tests import ``TOL`` from here (``from ..tolerances import TOL, rel``;
top-level tests ``from .tolerances import ...``), so a bound is set, and justified, once.
Each entry says what it bounds. The certified truth is refined on its support, so the
distances to planted solutions are at round-off (1e-15 measured); ``planted`` asks for
1e-9, far tighter than the 1e-6 a certificate accepts, and still 10^5 above what is
reached.
"""

from __future__ import annotations

import numpy as np

__all__ = ["TOL", "rel"]

TOL = {
    # ||x_truth - x_planted|| / ||x_planted|| on planted (certified) instances
    "planted": 1e-9,
    # raw primary vs raw second solver, real data (Truth.solver_distance)
    "agree_real": 1e-6,
    # raw primary vs raw second solver, complex data (SOC interior points, see settings)
    "agree_complex": 1e-4,
    # KKT / certificate residuals of a certified truth, recomputed in the test
    "kkt": 1e-12,
    # what the certificate check accepts (the HOC threshold)
    "cert": 1e-6,
}


def rel(a: np.ndarray, b: np.ndarray) -> float:
    """``||a - b|| / ||b||``."""
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))
