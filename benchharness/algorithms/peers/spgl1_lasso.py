"""The penalized LASSO at our tau from spgl1's constrained LASSO, ``spgl1.spg_lasso``.

spgl1 solves ``min ||A x - y||_2 s.t. ||x||_1 <= t``; the harness's LASSO is
``min tau ||x||_1 + ||A x - y||^2 / 2``. Their solutions coincide when
``t = ||x_lasso(tau)||_1``, which is not known beforehand. On the Pareto curve
``g(t) = min_{||x||_1 <= t} ||A x - y||^2 / 2`` (convex, decreasing) the derivative is
``g'(t) = -lambda(t)`` with ``lambda(t) = ||A^* r(t)||_inf`` (van den Berg and Friedlander
2008, sec. 2), and ``min_t g(t) + tau t`` is the penalized problem: its radius is the
root of ``lambda(t) = tau``. ``lambda`` is continuous and non-increasing, from
``lambda(0) = ||A^* y||_inf``; the adapter brackets the root and finds it by the
Illinois variant of regula falsi, each ``spg_lasso`` warm-started at the last x.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ...problem import Problem
from ...vocabulary import Objective
from ..batch import DEFAULT_MAX_ITER, DEFAULT_TOL
from ..method import own_stopping_rule
from ..per_tau import PeerColumn, PeerResult, run_each_tau
from ..references import References
from ..trace import Trace
from .availability import require
from .operator import peer_operator
from .spgl1_status import quiet, spgl1_status

__all__ = ["spgl1_lasso", "ROOT_STEPS", "DEFAULT_ROOT_TOL"]

#: Radii tried at most (bracketing and regula falsi together).
ROOT_STEPS = 60

#: ``|lambda(t) - tau| / tau`` accepted at spgl1's default ``opt_tol`` (1e-4).
DEFAULT_ROOT_TOL = 1e-6


def spgl1_lasso(
    problem: Problem,
    taus: Any,
    *,
    max_iter: int = DEFAULT_MAX_ITER,
    tol: float = DEFAULT_TOL,
    references: References | Mapping[str, Any] | None = None,
    root_tol: float | None = None,
    opt_tol: float | None = None,
    bp_tol: float | None = None,
    ls_tol: float | None = None,
    dec_tol: float | None = None,
) -> list[Trace]:
    """spgl1's constrained LASSO, its radius found so that it solves our LASSO at tau.

    **Objective**: ``min tau ||x||_1 + ||A x - y||^2 / 2``, judged against ``x_lasso(tau)``,
    reached as ``spg_lasso`` at the radius t with ``||A^* r(t)||_inf = tau`` (module notes:
    the exact conversion; no scaling constant is involved).

    **One iteration**: one spectral projected-gradient step of a ``spg_lasso`` call;
    ``iterations`` adds those of every radius tried (``info["radii"]``).

    **Stopping rule**: ``|lambda(t) - tau| <= root_tol * tau``, with the status of that
    radius's ``spg_lasso`` (``converged`` when it claimed success, ``failed`` when its line
    search failed); ``max_iter`` iterations over all radii or ``ROOT_STEPS`` radii without
    it: ``max_iter``. Each ``spg_lasso`` stops by spgl1's rule: relative duality gap
    ``|gap| / max(1, f) <= opt_tol``, an absolute test below ``f = ||r||^2/2 = 1``.
    ``lambda`` is read from inexact solves: below about ``opt_tol`` the root-finding sees
    noise, so ``root_tol`` much below ``opt_tol`` may not be met.

    **Settings**: ``opt_tol``, ``bp_tol``, ``ls_tol``, ``dec_tol`` (None: spgl1's
    defaults); ``root_tol`` (None: ``opt_tol`` when it is given, else
    ``DEFAULT_ROOT_TOL``: the root cannot be found more finely than the subproblems are
    solved, so one setting tightens both). ``tol`` does not apply (a ``ToleranceWarning``
    says to set ``opt_tol``).

    **Products**: every product goes through the problem's counted operator.
    """
    spgl1 = require("spgl1", "spgl1_lasso")
    own_stopping_rule("spgl1_lasso", tol, "opt_tol", opt_tol)
    options = {k: v for k, v in (("bp_tol", bp_tol), ("opt_tol", opt_tol), ("ls_tol", ls_tol),
                                 ("dec_tol", dec_tol)) if v is not None}
    accept = float(root_tol if root_tol is not None else
                   opt_tol if opt_tol is not None else DEFAULT_ROOT_TOL)

    def solve(view: Problem, tau: float, column: PeerColumn) -> PeerResult:
        if tau >= view.tau_max:  # x = 0 is the solution: radius 0
            return PeerResult(np.zeros(view.n, dtype=view.dtype), 0, "converged",
                              "tau >= ||A^* y||_inf: x = 0", {"radii": 0})
        curve = _ParetoCurve(spgl1, view, tau, max_iter, options)
        t_last, f_last = _illinois(curve, *_bracket(curve), accept * tau)
        found = abs(f_last) <= accept * tau  # x is the solution at t_last
        # the radius is right: the last subproblem's own verdict stands; else out of
        # iterations or of radii
        status = curve.last_status if found else "max_iter"
        text = (f"radius {t_last:.6g} after {curve.radii} radii, |lambda - tau| / tau = "
                f"{abs(f_last) / tau:.2e}; last {curve.message}")
        return PeerResult(curve.x, curve.used, status, text,
                          {"radii": curve.radii, "radius": t_last})

    return run_each_tau(problem, taus, algorithm="spgl1_lasso", objective="lasso",
                        max_iter=max_iter, tol=tol, references=references, solve=solve,
                        info={"root_tol": accept, **options})


spgl1_lasso.solves = Objective.LASSO  # type: ignore[attr-defined]


class _ParetoCurve:
    """``lambda(t) - tau`` read from ``spg_lasso`` at radius t, each solve warm-started at
    the last x; counts the iterations and radii spent and keeps the last status."""

    def __init__(self, spgl1: Any, view: Problem, tau: float, max_iter: int,
                 options: dict[str, float]) -> None:
        self.spgl1, self.view, self.tau = spgl1, view, tau
        self.max_iter, self.options = max_iter, options
        self.op = peer_operator(view)
        self.x = np.zeros(view.n, dtype=view.dtype)
        self.used, self.radii, self.last_status, self.message = 0, 0, "max_iter", ""

    @property
    def can_go_on(self) -> bool:
        return self.radii < ROOT_STEPS and self.used < self.max_iter

    def at(self, t: float) -> float:
        view = self.view
        with quiet():
            self.x, _, _, info = self.spgl1.spgl1(
                self.op, view.y, tau=t, sigma=0, x0=self.x, iter_lim=self.max_iter - self.used,
                iscomplex=view.is_complex, verbosity=0, **self.options)
        self.used += int(info["niters"])
        self.radii += 1
        self.last_status, self.message = spgl1_status(info["stat"])
        return float(info["gnorm"]) - self.tau  # lambda(t) - tau, non-increasing in t


def _bracket(curve: _ParetoCurve) -> tuple[float, float, float, float]:
    """``(lo, f(lo), hi, f(hi))`` with ``f(lo) > 0 >= f(hi)`` (unless out of budget),
    doubling the radius from that of one proximal-gradient step from 0."""
    view, tau = curve.view, curve.tau
    lo, f_lo = 0.0, view.tau_max - tau
    # the first radius is a scale-free guess
    g = np.abs(view.rmatvec(view.y))
    hi = float(np.sum(np.maximum(g - tau, 0.0))) / view.norm**2
    f_hi = curve.at(hi)
    while f_hi > 0 and curve.can_go_on:
        lo, f_lo, hi = hi, f_hi, 2.0 * hi
        f_hi = curve.at(hi)
    return lo, f_lo, hi, f_hi


def _illinois(curve: _ParetoCurve, lo: float, f_lo: float, hi: float, f_hi: float,
              accept: float) -> tuple[float, float]:
    """The root of f in ``[lo, hi]`` by the Illinois variant of regula falsi, to
    ``|f| <= accept``: the last radius tried and its f."""
    t_last, f_last = hi, f_hi
    side = 0
    # a subproblem whose line search failed still gives its lambda: go on
    while abs(f_last) > accept and curve.can_go_on:
        t_last = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        f_last = curve.at(t_last)
        if f_last > 0:  # Illinois: halve the kept end's value when it is kept twice
            lo, f_lo = t_last, f_last
            if side == -1:
                f_hi /= 2.0
            side = -1
        else:
            hi, f_hi = t_last, f_last
            if side == 1:
                f_lo /= 2.0
            side = 1
    return t_last, f_last
