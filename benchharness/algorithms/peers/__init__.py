"""Adapters for the solvers people use instead: each library judged by the same exact truths.

One module per adapter; each states its objective, its stopping rule, what one
iteration is, its settings and how its scaling converts to our tau (``docs/peers.md``).
The libraries are the optional extra ``peers`` (``pip install 'benchharness[peers]'``),
imported only when a method runs: without one its cells are ``unavailable``; a
real-only library on complex data gives ``unsupported``.
"""

from __future__ import annotations

from .pyproximal_admm import pyproximal_admm
from .pyproximal_fista import pyproximal_fista
from .skglm_lasso import skglm_lasso
from .sklearn_lars import sklearn_lars
from .sklearn_lasso import sklearn_alpha, sklearn_lasso
from .spgl1_bp import spgl1_bp
from .spgl1_lasso import spgl1_lasso

__all__ = ["spgl1_bp", "spgl1_lasso", "sklearn_lasso", "sklearn_lars", "skglm_lasso",
           "pyproximal_fista", "pyproximal_admm", "sklearn_alpha", "PEER_NAMES"]

#: The registered names of the peers, in the registry's order.
PEER_NAMES = ("spgl1_bp", "spgl1_lasso", "sklearn_lasso", "sklearn_lars", "skglm_lasso",
              "pyproximal_fista", "pyproximal_admm")
