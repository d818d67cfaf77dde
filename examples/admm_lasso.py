"""A plain ADMM for the LASSO, judged by benchharness as it is: a function of (A, y, tau).

Boyd, Parikh, Chu, Peleato and Eckstein, "Distributed optimization and statistical learning
via the alternating direction method of multipliers" (2011), sec. 6.4: split
``min tau ||z||_1 + ||A x - y||^2 / 2  s.t.  x = z``. The x-update solves
``(A^H A + rho I) x = A^H y + rho (z - u)``; with m < n it is cheaper through the m x m
matrix ``A A^H + rho I`` (matrix inversion lemma), factored once. Its own stopping rule is
Boyd's: primal and dual residuals below their tolerances, the claim the harness audits.

    import benchharness as bh
    from admm_lasso import admm_lasso          # with examples/ on PYTHONPATH
    p = bh.instances.make("gaussian", seed=0)
    t = bh.solve(p, admm_lasso, alpha=0.1, max_iter=2000)
    print(t.status, t.iterations, t.products)  # the set-up's 2m products included

or in a case file: ``[algorithms."admm_lasso:admm_lasso"]``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

import benchharness as bh


def soft(v, a):
    """Soft thresholding, real or complex: ``v / |v| * max(|v| - a, 0)``."""
    mag = np.abs(v)
    return v * (np.maximum(mag - a, 0.0) / np.maximum(mag, 1e-300))


@bh.method(solves="lasso")
def admm_lasso(A, y, tau, *, max_iter, callback, rho=1.0, abstol=1e-10, reltol=1e-8):
    """ADMM for the LASSO (Boyd et al. 2011, sec. 6.4), its own primal/dual stop."""
    m, n = A.shape
    AAh = A @ (A.H @ np.eye(m))            # A A^H: 2m products, counted like any other
    factor = scipy.linalg.cho_factor(AAh + rho * np.eye(m))
    Ahy = A.H @ y
    x = z = u = np.zeros(n, dtype=A.dtype)
    converged, iterations = False, 0
    while iterations < max_iter:
        iterations += 1
        q = Ahy + rho * (z - u)
        x = (q - A.H @ scipy.linalg.cho_solve(factor, A @ q)) / rho
        z_old, z = z, soft(x + u, tau / rho)
        u = u + x - z
        primal = np.linalg.norm(x - z)
        dual = rho * np.linalg.norm(z - z_old)
        converged = bool(
            primal <= np.sqrt(n) * abstol + reltol * max(np.linalg.norm(x), np.linalg.norm(z))
            and dual <= np.sqrt(n) * abstol + reltol * rho * np.linalg.norm(u))
        if callback(z) or converged:
            break
    return bh.Result(z, iterations=iterations, converged=converged,
                     message=f"primal residual {primal:.2e}, dual residual {dual:.2e}")
