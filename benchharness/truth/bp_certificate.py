"""The BP optimality certificate, checked in numpy on the original data: trust no solver.

For ``min ||x||_1 s.t. A x = y`` the dual is ``max Re(y^* w) s.t. ||A^* w||_inf <= 1``,
and an x with support S is optimal exactly when some w satisfies

.. math::

    A x = y, \\qquad A_S^* w = \\operatorname{sign}(x_S), \\qquad \\|A^* w\\|_\\infty \\le 1 ,

and then ``||x||_1 = Re(y^* w)`` (no duality gap). If moreover
``max_{i not in S} |(A^* w)_i| < 1``, every solution is supported in S with the phases
``s = sign(x_S)`` (``A^* w`` is a subgradient at every solution), so another solution
differs by ``diag(s) c`` with c *real* and ``A_S diag(s) c = 0``: x is the *unique*
solution when ``c -> A_S diag(s) c`` is injective on real c. For real data that is the
injectivity of ``A_S``; for complex data it allows ``|S|`` up to 2m, which noisy complex
BP solutions need. :func:`check_bp` measures each of these residuals for a given x and w.

For *any* w, weak duality gives a certified lower bound valid for every feasible x
(:func:`lower_bound`):

.. math::

    \\frac{\\operatorname{Re}(y^* w)}{\\|A^* w\\|_\\infty} \\le \\|x_{bp}\\|_1 ,

because ``Re(y^* w) = Re(x^* A^* w) <= ||x||_1 ||A^* w||_inf`` for every x with
``A x = y``. The report can thus show a certified gap for any iterate.

:func:`heuristic_optimality_check` is the heuristic optimality check (HOC) of
Lorenz, Pfetsch and Tillmann [1]_ applied to a solver's approximate x: guess the
support, recompute x on it by least squares (:mod:`.refine`), and look for a w --
the least-squares one ``A_S^* w = sign(x_S)``, the solvers' own duals projected onto
that constraint, and, when those fail, the one of largest margin
(:func:`~.bp_margin.lp_certificate`). It does
not give up when the least-squares certificate fails (the paper's array-imaging
matrix, where it reaches 1.02-1.11).

References
----------
.. [1] D. A. Lorenz, M. E. Pfetsch, A. M. Tillmann, "Solving basis pursuit: heuristic
   optimality check and solver comparison", ACM TOMS 41(2), 2015.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from ..linalg import Matrix, columns, matvec, rcond_triangular, rmatvec
from .bp_margin import lp_certificate
from .compression import SupportFit, least_squares_dual
from .refine import (
    equicorrelation_candidates,
    injective_on_phases,
    refine_bp_newton,
    sign,
    support_candidates,
)
from .settings import CERT_TOL, MAX_BLOCK_ENTRIES, UNIQUE_MARGIN, TruthSettings

__all__ = [
    "BPCertificate",
    "lower_bound",
    "least_squares_dual",
    "check_bp",
    "heuristic_optimality_check",
]

_TINY = np.finfo(float).tiny

#: A certified x whose primal residual is below this is exact to round-off.
_ROUND_OFF = 1e-13


@dataclass(frozen=True, eq=False)
class BPCertificate:
    """The residuals of the BP optimality conditions for one (x, w).

    Attributes
    ----------
    primal_residual : ``||A x - y|| / ||y||``
    dual_infeasibility : ``max(||A^* w||_inf - 1, 0)``
    sign_residual : ``||A_S^* w - sign(x_S)||_inf``
    duality_gap : ``| ||x||_1 - Re(y^* w) | / ||x||_1``
    lower_bound : ``Re(y^* w) / ||A^* w||_inf`` (certified, any w)
    off_support_max : ``max_{i not in S} |(A^* w)_i|`` (uniqueness needs it below 1)
    passed : every residual above is at most ``tol``: x is optimal (to tol)
    unique : ``off_support_max <= 1 - UNIQUE_MARGIN`` and ``A_S diag(s)`` injective on
        real vectors
    method : where w came from (``least_squares``, ``solver_dual``, ``newton``, ``lp``,
        ``given``)
    """

    primal_residual: float
    dual_infeasibility: float
    sign_residual: float
    duality_gap: float
    lower_bound: float
    off_support_max: float
    passed: bool
    unique: bool
    tol: float
    method: str
    support: np.ndarray = field(repr=False)
    w: np.ndarray | None = field(default=None, repr=False)

    @property
    def certified(self) -> bool:
        """Optimal and unique: the x is *the* BP solution."""
        return self.passed and self.unique

    @property
    def violation(self) -> float:
        """The largest residual relative to ``tol`` (``<= 1`` means passed)."""
        return max(self.primal_residual, self.dual_infeasibility, self.sign_residual,
                   self.duality_gap) / self.tol

    def residuals(self) -> dict[str, float]:
        """The residuals by name, as ``Truth.certificate`` stores them."""
        return {
            "primal_residual": self.primal_residual,
            "dual_infeasibility": self.dual_infeasibility,
            "sign_residual": self.sign_residual,
            "duality_gap": self.duality_gap,
            "lower_bound": self.lower_bound,
            "off_support_max": self.off_support_max,
            "support_size": float(self.support.size),
        }

    def describe(self) -> str:
        """One line saying what holds and what fails."""
        verdict = ("certified unique optimum" if self.certified else
                   "optimal, uniqueness not certified" if self.passed else "not certified")
        return (f"{verdict} (w from {self.method}): primal {self.primal_residual:.1e}, "
                f"dual infeas. {self.dual_infeasibility:.1e}, sign {self.sign_residual:.1e}, "
                f"gap {self.duality_gap:.1e}, max off-support |A^*w| {self.off_support_max:.6f}, "
                f"|S| = {self.support.size}, tol {self.tol:g}")


def lower_bound(A: Matrix, y: np.ndarray, w: np.ndarray) -> float:
    """``Re(y^* w) / ||A^* w||_inf``: a certified lower bound on ``||x_bp||_1`` for any w.

    Parameters
    ----------
    A : ndarray or LinearOperator (m x n)
    y : ndarray (m,)
    w : ndarray (m,)
        Any vector (a dual iterate, a scaled residual, ...). ``-inf`` when ``A^* w = 0``.
    """
    g = float(np.max(np.abs(rmatvec(A, w)))) if w.size else 0.0
    if g == 0.0:
        return float("-inf")
    return float(np.vdot(y, w).real) / g


def _project_dual(AS: np.ndarray, s: np.ndarray, w: np.ndarray) -> np.ndarray:
    """The nearest w' to w with ``A_S^* w' = s`` exactly (a solver's dual, made exact on S)."""
    if AS.shape[1] == 0:
        return w
    return w + least_squares_dual(AS, s - AS.conj().T @ w)


def check_bp(
    A: Matrix,
    y: np.ndarray,
    x: np.ndarray,
    *,
    w: np.ndarray | None = None,
    support: np.ndarray | None = None,
    tol: float = CERT_TOL,
    method: str = "given",
    injective: bool | None = None,
) -> BPCertificate:
    """Measure the BP optimality conditions of x with the dual vector w.

    Parameters
    ----------
    A, y : the data (A dense or a LinearOperator).
    x : ndarray (n,)
        The candidate, *as given*: a perturbed or feasible-but-suboptimal x fails.
    w : ndarray (m,), optional
        The dual vector; by default the least-squares one on the support of x.
    support : ndarray, optional
        S; by default the nonzeros of x (entries above 1e-12 of the largest).
    tol : float
        Acceptance threshold of every relative residual.
    injective : bool, optional
        Whether ``A_S diag(s)`` is injective on real vectors, when the caller already
        knows it for this S and s (the check of several w on one support); else computed.
    """
    x = np.asarray(x)
    a = np.abs(x)
    if support is None:
        top = float(a.max()) if a.size else 0.0
        support = np.flatnonzero(a > 1e-12 * top) if top > 0 else np.array([], int)
    support = np.asarray(support, dtype=int)
    s = sign(x[support])
    # A_S only when needed (an operator's m x |S| block can be gigabytes at m = 10^5)
    AS = columns(A, support) if w is None or injective is None else None
    if w is None:
        assert AS is not None
        w = least_squares_dual(AS, s) if support.size else np.zeros(y.shape, dtype=y.dtype)
        method = "least_squares"
    ny = float(np.linalg.norm(y))
    r = matvec(A, x) - y
    primal = float(np.linalg.norm(r)) / (ny if ny > 0 else 1.0)
    g = rmatvec(A, w)
    ag = np.abs(g)
    gmax = float(ag.max()) if ag.size else 0.0
    off = np.ones(ag.size, dtype=bool)
    off[support] = False
    off_max = float(ag[off].max()) if off.any() else 0.0
    sign_res = float(np.max(np.abs(g[support] - s))) if support.size else 0.0
    l1 = float(a.sum())
    yw = float(np.vdot(y, w).real)
    gap = abs(l1 - yw) / (l1 if l1 > 0 else 1.0)
    dual_inf = max(gmax - 1.0, 0.0)
    lb = yw / gmax if gmax > 0 else (0.0 if ny == 0 else float("-inf"))
    passed = max(primal, dual_inf, sign_res, gap) <= tol
    if injective is None:
        assert AS is not None
        injective = injective_on_phases(AS, s)
    unique = off_max <= 1.0 - UNIQUE_MARGIN and injective
    return BPCertificate(
        primal_residual=primal, dual_infeasibility=dual_inf, sign_residual=sign_res,
        duality_gap=gap, lower_bound=lb, off_support_max=off_max, passed=bool(passed),
        unique=bool(unique), tol=tol, method=method, support=support, w=w,
    )


def _qr(AS: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Thin QR of a well-conditioned ``A_S`` of full column rank (else None)."""
    if AS.shape[1] == 0 or AS.shape[1] > AS.shape[0]:
        return None
    Q, R = np.linalg.qr(AS)
    return (Q, R) if rcond_triangular(R) > 1e-10 else None


def _least_norm(AS: np.ndarray | None, qr: tuple[np.ndarray, np.ndarray] | None,
                s: np.ndarray, fit: SupportFit | None = None) -> np.ndarray:
    """Least-norm w with ``A_S^* w = s``: from the Gram factor (``fit``, A_S not formed)
    or the QR when there is one."""
    if fit is not None:
        return fit.least_norm(s)
    assert AS is not None
    if qr is None:
        return np.linalg.lstsq(AS.conj().T, s, rcond=None)[0]
    Q, R = qr
    return np.asarray(Q @ sla.solve_triangular(R, s, trans="C"))


def _adjoint_on(AS: np.ndarray | None, d: np.ndarray, fit: SupportFit | None) -> np.ndarray:
    """``A_S^* d``, from the Gram factor's operator when there is one."""
    if fit is not None:
        return fit.adjoint(d)
    assert AS is not None
    return AS.conj().T @ d


def _better(a: BPCertificate | None, b: BPCertificate) -> bool:
    """Is b a better certificate than a? Certified first, then passed, then smaller residuals."""
    if a is None:
        return True
    rank_a = (a.certified, a.passed)
    rank_b = (b.certified, b.passed)
    if rank_a != rank_b:
        return rank_b > rank_a
    if b.passed:
        # Among passing ones the most exact x: a high-dynamic-range x whose tiny entries
        # were dropped from S can still pass at tol, with a larger primal residual.
        return (b.primal_residual, b.violation) < (a.primal_residual, a.violation)
    return b.violation < a.violation


def heuristic_optimality_check(
    A: Matrix,
    y: np.ndarray,
    x: np.ndarray,
    *,
    duals: Sequence[np.ndarray] = (),
    basis: np.ndarray | None = None,
    max_size: int | None = None,
    scale: float | None = None,
    tol: float = CERT_TOL,
    use_lp: bool = True,
    settings: TruthSettings | None = None,
) -> tuple[np.ndarray, BPCertificate]:
    """The HOC of [1]_: refine a solver's x on its support and certify the refined x.

    Parameters
    ----------
    A, y : ndarray
        The original (dense) data.
    x : ndarray
        A solver's approximate BP solution.
    duals : sequence of ndarray
        The solvers' dual vectors w (``A^* w in d||x||_1`` convention), tried after
        the least-squares w, each projected to satisfy ``A_S^* w = sign(x_S)`` exactly.
    basis : ndarray, optional
        ``U_r`` of a numerically rank-deficient A (for the LP certificate).
    max_size : int, optional
        Largest support tried (default: the numerical rank, or m).
    scale : float, optional
        The size of x below which it counts as 0 (default ``||y|| / ||A||_2``).
    use_lp : bool
        Solve the LP certificate when no other w certifies.

    Returns
    -------
    x_hat, certificate
        The refined x (x itself if no support could be refined) and the best
        certificate found; ``certificate.certified`` says whether it proves x_hat is
        the unique solution.
    """
    cplx = bool(np.issubdtype(A.dtype, np.complexfloating) or np.iscomplexobj(y))
    rank = (max_size if max_size is not None else
            basis.shape[1] if basis is not None else A.shape[0])
    # A unique complex solution can have up to 2 rank - 1 nonzeros (see check_bp).
    limit = 2 * rank - 1 if cplx else rank
    if scale is None:
        scale = float(np.linalg.norm(y)) / max(float(np.linalg.norm(A, 2)), _TINY)
    duals = [d for d in duals if d is not None]
    best = _Best(x=np.asarray(x))
    for S in _candidate_supports(A, x, duals, limit, scale):
        _try_support(A, y, x, S, duals, cplx, tol, best)
        if best.exact:
            break
    if use_lp and isinstance(A, np.ndarray) and not best.certified:
        _try_lp(A, y, best, basis, tol, settings)
    if best.cert is None:
        return np.asarray(x), check_bp(A, y, x, tol=tol)
    return best.x, best.cert


@dataclass
class _Best:
    """The best certificate found so far (:func:`_better`) and its x; ``feasible`` lists
    ``(primal residual, S, x)`` of every refined x within tol of ``A x = y``."""

    x: np.ndarray
    cert: BPCertificate | None = None
    feasible: list[tuple[float, np.ndarray, np.ndarray]] = field(default_factory=list)

    @property
    def certified(self) -> bool:
        return self.cert is not None and self.cert.certified

    @property
    def exact(self) -> bool:
        """Certified to round-off: no later candidate can be more exact."""
        cert = self.cert
        return cert is not None and cert.certified and cert.primal_residual <= _ROUND_OFF

    def offer(self, cert: BPCertificate, x: np.ndarray) -> None:
        if _better(self.cert, cert):
            self.cert, self.x = cert, x


def _candidate_supports(A: Matrix, x: np.ndarray, duals: Sequence[np.ndarray], limit: int,
                        scale: float) -> list[np.ndarray]:
    """The supports to try, each once: from the entries of x, then the equicorrelation
    sets of each dual."""
    candidates = support_candidates(x, max_size=limit, scale=scale)
    for d in duals:
        candidates += equicorrelation_candidates(np.abs(rmatvec(A, d)), max_size=limit)
    seen: set[bytes] = set()
    unique = []
    for S in candidates:
        if S.tobytes() not in seen:
            seen.add(S.tobytes())
            unique.append(S)
    return unique


def _try_support(A: Matrix, y: np.ndarray, x: np.ndarray, S: np.ndarray,
                 duals: Sequence[np.ndarray], cplx: bool, tol: float, best: _Best) -> None:
    """Refine x on S and check each candidate dual for each refined x."""
    # An operator with a closed-form Gram (real data) is factored through G_SS, never
    # forming A_S (compression.SupportFit): 1000 columns at m = 10^5 are 800 MB.
    fit = SupportFit.of(A, S) if not cplx and SupportFit.gram_path(A, S.size) else None
    gram = fit is not None or (not cplx and SupportFit.gram_path(A, S.size))
    if not isinstance(A, np.ndarray) and not gram and A.shape[0] * S.size > MAX_BLOCK_ENTRIES:
        return  # |S| products with the operator and a block too large to hold
    AS = None if gram else columns(A, S)
    # One QR of A_S serves the least-squares x, every least-norm dual and (real
    # data) injectivity: on noisy 1000 x 5000 data |S| = m = 1000, where each
    # factorization is a noticeable part of the truth.
    qr = None if AS is None else _qr(AS)
    for xh, w_newton in _refined(A, y, x, S, duals, cplx, qr, fit):
        s = sign(xh[S])
        if S.size and np.any(s == 0):
            continue
        inj = ((qr is not None or fit is not None or S.size == 0) if not cplx else
               injective_on_phases(AS, s))  # type: ignore[arg-type]
        for w, how in _trial_duals(y, S, s, duals, w_newton, AS, qr, fit):
            cert = check_bp(A, y, xh, w=w, support=S, tol=tol, method=how, injective=inj)
            best.offer(cert, xh)
        if cert.primal_residual <= tol:
            best.feasible.append((cert.primal_residual, S, xh))


def _refined(A: Matrix, y: np.ndarray, x: np.ndarray, S: np.ndarray,
             duals: Sequence[np.ndarray], cplx: bool,
             qr: tuple[np.ndarray, np.ndarray] | None, fit: SupportFit | None
             ) -> list[tuple[np.ndarray, np.ndarray | None]]:
    """Proposals (x_hat, w from the refinement or None): least squares on S, and for
    complex data with A_S not injective the Newton solution of the optimality system
    from each dual."""
    if S.size == 0 or qr is not None or fit is not None:
        xh = np.zeros(A.shape[1], dtype=np.result_type(A.dtype, y, float))
        if fit is not None:
            xh[S] = fit.solve(y)
        elif qr is not None:
            Q, R = qr
            xh[S] = sla.solve_triangular(R, Q.conj().T @ y)
        return [(xh, None)]
    if not (cplx and S.size):
        return []
    # A_S not injective (|S| > m): only the Newton system determines x here.
    found = (refine_bp_newton(A, y, S, np.asarray(x), d) for d in duals)
    return [sol for sol in found if sol is not None]


def _trial_duals(y: np.ndarray, S: np.ndarray, s: np.ndarray, duals: Sequence[np.ndarray],
                 w_newton: np.ndarray | None, AS: np.ndarray | None,
                 qr: tuple[np.ndarray, np.ndarray] | None, fit: SupportFit | None
                 ) -> list[tuple[np.ndarray, str]]:
    """The duals to check x_hat with: the least-squares one, each solver dual projected
    to ``A_S^* w = s``, and the Newton one."""
    trials = [(_least_norm(AS, qr, s, fit) if S.size else np.zeros_like(y), "least_squares")]
    trials += [(d + _least_norm(AS, qr, s - _adjoint_on(AS, d, fit), fit) if S.size
                else d, "solver_dual") for d in duals]
    if w_newton is not None:
        trials.append((w_newton, "newton"))
    return trials


def _try_lp(A: np.ndarray, y: np.ndarray, best: _Best, basis: np.ndarray | None, tol: float,
            settings: TruthSettings | None) -> None:
    """The LP certificate on the two most exact feasible refinements."""
    for _, S, xh in sorted(best.feasible, key=lambda t: t[0])[:2]:
        s = sign(xh[S])
        w_lp = lp_certificate(A, S, s, basis=basis, settings=settings)
        if w_lp is None:
            continue
        cert = check_bp(A, y, xh, w=_project_dual(A[:, S], s, w_lp), support=S, tol=tol,
                        method="lp")
        best.offer(cert, xh)
        if cert.certified:
            break
