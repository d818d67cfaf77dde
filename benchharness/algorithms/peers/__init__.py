"""Adapters for the solvers people use instead: each library judged by the same exact truths.

One module per adapter; each states its objective, its stopping rule, what one
iteration is, its settings and how its scaling converts to our tau (``docs/peers.md``).
The libraries are the optional extra ``peers`` (``pip install 'benchharness[peers]'``),
imported only when a method runs: without one its cells are ``unavailable``; a
real-only library on complex data gives ``unsupported``.
"""

from __future__ import annotations

from .sklearn_lasso import sklearn_alpha

__all__ = ["sklearn_alpha", "PEER_NAMES"]

#: The registered names of the peers, in the registry's order; each is the function of
#: the module of the same name (``peers.spgl1_bp.spgl1_bp``, ...).
PEER_NAMES = ("spgl1_bp", "spgl1_lasso", "spgl1_bpdn", "sklearn_lasso", "sklearn_lars",
              "skglm_lasso", "celer_lasso", "pyproximal_fista", "pyproximal_admm")
