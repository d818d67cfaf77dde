"""Shared fixtures of the truth tests; ``TOL`` and ``rel`` are the suite's
(``tests/tolerances.py``)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import pytest
from threadpoolctl import threadpool_limits

import benchharness as bh
from benchharness.truth.bp_certificate import heuristic_optimality_check
from benchharness.truth.conditioning import condition
from benchharness.truth.settings import CERT_TOL, TruthSettings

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


@dataclass(frozen=True)
class FullBP:
    """The reference of the column-generation tests: BP in one solve on all n columns."""

    x: np.ndarray | None
    objective: float
    certified: bool
    message: str


def full_bp_program(A: np.ndarray, y: np.ndarray):
    """``min ||x||_1 s.t. A x = y`` on every column, in CVXPY (complex x for complex data)."""
    x = cp.Variable(A.shape[1], complex=bool(np.iscomplexobj(A) or np.iscomplexobj(y)))
    eq = A @ x == y
    return cp.Problem(cp.Minimize(cp.norm1(x)), [eq]), x, eq


def full_bp(p: bh.Problem) -> FullBP:
    """BP on all columns of a dense (or densified) A: CVXPY + Clarabel at 1e-10 on the
    data scaled and compressed to the numerical range (the imaging matrix needs it), then
    the heuristic optimality check on the original data -- no working set anywhere."""
    A = p.dense()
    cond = condition(A, p.y, compress=True)
    prob, x, eq = full_bp_program(cond.A, cond.y)
    settings = TruthSettings.for_data(is_complex=p.is_complex)
    prob.solve(solver=cp.CLARABEL, **settings.clarabel_options())
    if x.value is None or eq.dual_value is None:
        return FullBP(None, float("inf"), False, f"clarabel: {prob.status}")
    w = cond.w_out(-np.asarray(eq.dual_value).ravel())
    x_hat, cert = heuristic_optimality_check(
        A, p.y, cond.x_out(np.asarray(x.value).ravel()), duals=[w], basis=cond.basis,
        max_size=cond.rank, scale=cond.x_scale, tol=CERT_TOL, settings=settings)
    return FullBP(x_hat, float(np.abs(x_hat).sum()), cert.certified, cert.describe())
