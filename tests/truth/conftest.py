"""Shared fixtures of the truth tests; ``TOL`` and ``rel`` are the suite's
(``tests/tolerances.py``)."""

from __future__ import annotations

import warnings

import pytest
from threadpoolctl import threadpool_limits

import benchharness as bh

from ..tolerances import TOL, rel  # noqa: F401  (the suite's; the truth tests import them here)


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
