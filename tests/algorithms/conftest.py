"""Shared instances and exact references for the algorithm tests.

References come from the truth module (certified BP and LASSO solutions) or from what
a family plants and proves (``certified``: x is the unique BP solution;
``certified_lasso``: x is the unique LASSO minimizer at ``meta["lam"]``).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pytest

import benchharness as bh

from ..tolerances import rel  # noqa: F401  (the suite's; the algorithm tests import it here)


@dataclass(frozen=True)
class Case:
    """A problem with its exact BP solution (and LASSO solutions at ``alphas``)."""

    problem: bh.Problem
    x_bp: np.ndarray
    alphas: tuple[float, ...] = ()
    x_lasso: np.ndarray | None = None  # (n, len(alphas))


def _quiet(name: str, **params) -> bh.Problem:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the imaging matrix's rank-deficiency warning
        return bh.instances.make(name, **params)


def _certified_bp(p: bh.Problem) -> np.ndarray:
    t = bh.truth.basis_pursuit(p)
    assert t.status == "certified", t.message
    return t.x


def _lasso(p: bh.Problem, alphas: tuple[float, ...]) -> np.ndarray:
    ts = bh.truth.lasso(p, p.tau(np.asarray(alphas)))
    assert all(t.status == "certified" for t in ts), [t.status for t in ts]
    return np.stack([t.x for t in ts], axis=1)


#: alphas < 1 at which the LASSO truths are computed
LASSO_ALPHAS = (0.05, 0.2, 0.5)


@pytest.fixture(scope="session")
def gaussian() -> Case:
    """Real Gaussian 60 x 200, 6-sparse: truth-module BP and LASSO solutions."""
    p = _quiet("gaussian", seed=0, m=60, n=200, k=6)
    return Case(p, _certified_bp(p), LASSO_ALPHAS, _lasso(p, LASSO_ALPHAS))


@pytest.fixture(scope="session")
def certified_complex() -> Case:
    """Complex certified 60 x 200, 6-sparse: x_true is the unique BP solution (certificate)."""
    p = _quiet("certified", seed=0, m=60, n=200, k=6, complex=True)
    return Case(p, p.x_true, LASSO_ALPHAS, _lasso(p, LASSO_ALPHAS))


@pytest.fixture(scope="session")
def imaging_problem() -> bh.Problem:
    """The paper's 100 x 1681 array-imaging instance, four scatterers, noiseless, raw scale."""
    return _quiet("array_imaging")


@pytest.fixture(scope="session")
def imaging(imaging_problem) -> Case:
    """... with its certified BP solution (the truth module; about 8 s)."""
    return Case(imaging_problem, _certified_bp(imaging_problem))
