"""FISTA: the Beck-Teboulle O(1/k^2) bound on the objective gap, and its gain over ISTA."""

from __future__ import annotations

import numpy as np

from benchharness.algorithms import fista, ista


def test_fista_objective_gap_obeys_the_beck_teboulle_bound(gaussian):
    """F(x_k) - F* <= 2 L ||x_0 - x*||^2 / (k + 1)^2 at every iteration (x_0 = 0)."""
    p = gaussian.problem
    L = p.norm**2
    for j, tau in enumerate(p.tau(np.asarray(gaussian.alphas))):
        x_star = gaussian.x_lasso[:, j]
        f_star = tau * np.sum(np.abs(x_star)) + 0.5 * np.linalg.norm(p.A @ x_star - p.y) ** 2
        (t,) = fista(p, [tau], max_iter=400, tol=0)
        k = t.history["iteration"].to_numpy()
        gap = t.history["objective"].to_numpy() - f_star
        bound = 2 * L * np.linalg.norm(x_star) ** 2 / (k + 1) ** 2
        assert np.all(gap <= bound + 1e-12 * f_star)
        assert gap[-1] <= 1e-9 * f_star  # and it does converge


def test_fista_needs_fewer_iterations_than_ista_at_small_alpha(gaussian):
    p = gaussian.problem
    tau = p.tau([0.05])
    refs = {"x_lasso": gaussian.x_lasso[:, :1]}
    (i,) = ista(p, tau, max_iter=3000, tol=0, references=refs)
    (f,) = fista(p, tau, max_iter=3000, tol=0, references=refs)
    assert f.first_reached["x_lasso"][1e-6] < i.first_reached["x_lasso"][1e-6]
