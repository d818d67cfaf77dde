"""Shared tolerances and fixtures of the truth tests.

``TOL`` is the one tolerance table every test here reads; each entry says what it
bounds. The certified truth is refined on its support, so the distances to planted
solutions are at round-off (1e-15 measured); the table asks for 1e-9, far tighter
than the issue's 1e-6, and still 10^5 above what is reached.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

import benchharness as bh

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


@pytest.fixture(autouse=True)
def _no_env_cache(monkeypatch):
    """A developer's BENCHHARNESS_CACHE must not turn the tests into cache reads."""
    monkeypatch.delenv(bh.truth.CACHE_ENV, raising=False)


@pytest.fixture(scope="session")
def imaging():
    """The paper's 100 x 1681 complex array-imaging instance (4 scatterers) and its BP truth."""
    with warnings.catch_warnings(), threadpool_limits(limits=1, user_api="blas"):
        warnings.simplefilter("ignore")  # RankDeficiencyWarning: the point of the instance
        p = bh.instances.make("array_imaging", seed=0)
        return p, bh.truth.basis_pursuit(p, cache=False)
