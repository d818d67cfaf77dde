"""Small certified instances for the peer adapters: planted x that are provably the
unique BP solution (``certified``) or the unique LASSO minimizer at ``meta["lam"]``
(``certified_lasso``), so no solver stands between a peer and its reference."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import benchharness as bh


@pytest.fixture(scope="session")
def rel():
    """``rel(x, ref) = ||x - ref|| / ||ref||``."""
    return lambda x, ref: float(np.linalg.norm(x - ref) / np.linalg.norm(ref))


def _make(name: str, **params) -> bh.Problem:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return bh.instances.make(name, **params)


@pytest.fixture(scope="session")
def bp_real() -> bh.Problem:
    return _make("certified", seed=0, m=60, n=200, k=6)


@pytest.fixture(scope="session")
def bp_complex() -> bh.Problem:
    return _make("certified", seed=0, m=60, n=200, k=6, complex=True)


@pytest.fixture(scope="session")
def lasso_real() -> bh.Problem:
    return _make("certified_lasso", seed=0, m=60, n=200, k=6, alpha=0.2)


@pytest.fixture(scope="session")
def lasso_complex() -> bh.Problem:
    return _make("certified_lasso", seed=0, m=60, n=200, k=6, alpha=0.2, complex=True)


@pytest.fixture(scope="session")
def imaging() -> bh.Problem:
    """The paper's raw-scale imaging matrix (||A|| ~ 3e-5): x_true is four scatterers."""
    return _make("array_imaging")
