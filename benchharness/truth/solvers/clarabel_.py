"""Clarabel called directly on our own conic formulation (no CVXPY): the complex second solver.

For complex data there is no LP/QP solver to cross-check with, so the second opinion
is Clarabel's interior-point method fed by a canonicalization written here, not by
CVXPY's -- a different formulation path to the same maths. Complex numbers are
embedded as ``x = x_r + i x_i``; the modulus ``|x_j| <= t_j`` is the 3-d second-order
cone ``(t_j, x_r_j, x_i_j) in SOC``. Real data uses ``-t <= x <= t``.

BP:    ``min 1^T t  s.t.  A x = y,  |x_j| <= t_j``.
BP's dual: ``max Re(y^* w)  s.t.  |a_j^* w| <= 1`` (:func:`solve_bp_dual`), x from the
cone multipliers.
LASSO: ``min tau 1^T t + 1/2 ||r||^2  s.t.  A x - r = y,  |x_j| <= t_j``.
BPDN:  ``min 1^T t  s.t.  A x - r = y,  |x_j| <= t_j,  ||r||_2 <= s``.

Clarabel's form is ``min 1/2 z^T P z + q^T z  s.t.  A_c z + s = b,  s in K``.
"""

from __future__ import annotations

import time
from typing import Any, NamedTuple

import clarabel
import numpy as np
import scipy.sparse as sp

from ...errors import SolverError
from ..settings import TruthSettings
from . import SolveOutcome, count_solve, version_of

__all__ = ["solve_bp", "solve_bp_dual", "solve_lasso", "solve_bpdn", "NAME"]

NAME = "clarabel"

#: Clarabel status -> canonical outcome status (as CVXPY's CLARABEL.STATUS_MAP does).
_STATUS = {
    "Solved": "optimal",
    "AlmostSolved": "inaccurate",
    "PrimalInfeasible": "infeasible",
    "AlmostPrimalInfeasible": "infeasible",
    "DualInfeasible": "failed",
    "AlmostDualInfeasible": "failed",
    "MaxIterations": "failed",
    "MaxTime": "timeout",
    "NumericalError": "failed",
    "InsufficientProgress": "failed",
}


def _embed(A: np.ndarray) -> sp.csc_matrix:
    """Real embedding of ``x -> A x`` acting on ``(x_r, x_i)``: ``[[A_r, -A_i], [A_i, A_r]]``."""
    if not np.iscomplexobj(A):
        return sp.csc_matrix(A)
    Ar, Ai = A.real, A.imag
    return sp.csc_matrix(np.block([[Ar, -Ai], [Ai, Ar]]))


def _modulus_rows(n: int, complex_: bool, offset_t: int, nvar: int) -> tuple[sp.csc_matrix, list]:
    """Constraint rows and cones for ``|x_j| <= t_j`` (x first in z, t at ``offset_t``)."""
    if complex_:
        # rows (t_j, x_r_j, x_i_j) of -z, so s = (t_j, x_r_j, x_i_j) in SOC(3)
        rows = np.arange(3 * n)
        cols = np.empty(3 * n, dtype=int)
        cols[0::3] = offset_t + np.arange(n)
        cols[1::3] = np.arange(n)
        cols[2::3] = n + np.arange(n)
        G = sp.csc_matrix((-np.ones(3 * n), (rows, cols)), shape=(3 * n, nvar))
        return G, [clarabel.SecondOrderConeT(3) for _ in range(n)]
    eye = sp.identity(n, format="csc")
    zeros = sp.csc_matrix((n, nvar - 2 * n))
    # s = t - x >= 0 and s = t + x >= 0
    G = sp.vstack([sp.hstack([eye, -eye, zeros]), sp.hstack([-eye, -eye, zeros])]).tocsc()
    return G, [clarabel.NonnegativeConeT(2 * n)]


def _settings(settings: TruthSettings) -> clarabel.DefaultSettings:
    s = clarabel.DefaultSettings()
    s.verbose = False
    for k, v in settings.clarabel_options().items():
        setattr(s, k, v)
    return s


def _run(
    P: sp.csc_matrix,
    q: np.ndarray,
    Ac: sp.csc_matrix,
    b: np.ndarray,
    cones: list,
    settings: TruthSettings,
    t_start: float,
) -> tuple[str, np.ndarray | None, np.ndarray | None, float, int, str]:
    """Solve; return (status, z, dual z, setup seconds, iterations, message)."""
    count_solve(NAME)
    t_setup = time.perf_counter()
    try:
        solver = clarabel.DefaultSolver(sp.triu(P).tocsc(), q, Ac, b, cones, _settings(settings))
        setup = time.perf_counter() - t_start
        sol = solver.solve()
    except MemoryError as exc:  # a problem too large for this machine: a failed solve
        return "failed", None, None, time.perf_counter() - t_setup, -1, f"clarabel: {exc!r}"
    except Exception as exc:  # Clarabel refuses bad data with a bare Exception: a bug here
        raise SolverError(f"clarabel refused the problem data: {exc}") from exc
    except BaseException as exc:
        # A Rust panic inside the solve surfaces as pyo3's PanicException (a
        # BaseException): the solve failed; anything else (KeyboardInterrupt) goes on.
        if type(exc).__name__ != "PanicException":
            raise
        return "failed", None, None, time.perf_counter() - t_setup, -1, f"clarabel panicked: {exc}"
    raw = str(sol.status)
    status = _STATUS.get(raw, "failed")
    z = np.array(sol.x) if status in ("optimal", "inaccurate") else None
    dual = np.array(sol.z) if z is not None else None
    return status, z, dual, setup, int(sol.iterations), f"clarabel: {raw}"


def solve_bp(A: np.ndarray, y: np.ndarray, settings: TruthSettings) -> SolveOutcome:
    """``min ||x||_1 s.t. A x = y`` (real or complex A) by a direct Clarabel call."""
    t0 = time.perf_counter()
    m, n = A.shape
    cplx = bool(np.iscomplexobj(A) or np.iscomplexobj(y))
    nx = 2 * n if cplx else n
    nvar = nx + n
    E = _embed(A)
    Aeq = sp.hstack([E, sp.csc_matrix((E.shape[0], n))]).tocsc()
    beq = np.r_[y.real, y.imag] if cplx else np.asarray(y, dtype=float)
    G, cones = _modulus_rows(n, cplx, nx, nvar)
    Ac = sp.vstack([Aeq, G]).tocsc()
    b = np.r_[beq, np.zeros(G.shape[0])]
    q = np.r_[np.zeros(nx), np.ones(n)]
    P = sp.csc_matrix((nvar, nvar))
    status, z, dual, setup, iters, msg = _run(
        P, q, Ac, b, [clarabel.ZeroConeT(Aeq.shape[0]), *cones], settings, t0
    )
    x = w = None
    if z is not None:
        x = z[:n] + 1j * z[n : 2 * n] if cplx else z[:n]
        zeq = dual[: Aeq.shape[0]]  # type: ignore[index]
        # Clarabel's KKT: q + A_c^T z = 0 with z in the dual cones. In x it reads
        # A^* z_eq = (the cone multipliers' x part), which complementarity with
        # (t_j, x_j) on the cone boundary makes -x_j/|x_j| (t-part 1). So w = -z_eq
        # has A^* w in d||x||_1; test_solvers checks it against the certificate.
        w = -(zeq[:m] + 1j * zeq[m:]) if cplx else -zeq
    return SolveOutcome(
        solver=NAME, version=version_of("clarabel"), status=status, x=x, dual=w,
        seconds=time.perf_counter() - t0, setup_seconds=setup, iterations=iters, message=msg,
    )


def solve_bp_dual(A: np.ndarray, y: np.ndarray, settings: TruthSettings) -> SolveOutcome:
    """BP's dual ``max Re(y^* w) s.t. |a_j^* w| <= 1`` by a direct Clarabel call; x is
    its cone multiplier.

    Its variables are the m entries of w (2m real ones for complex data), where the
    primal has n moduli and their bounds: on the coherent 1024 x 2048 complex Sparco
    001 (whose every column a restricted solve prices in) this program took 47 s where
    the primal SOCP took 82 s, both at 1 thread under load 4 (docs/sparco.md).

    Real data: ``s = (1 - A^T w, 1 + A^T w) >= 0`` with multipliers ``(z_+, z_-)``;
    Clarabel's stationarity ``q + G^T z = 0`` reads ``A (z_+ - z_-) = y``, so
    ``x = z_+ - z_-``. Complex data: ``(1, Re a_j^* w, Im a_j^* w)`` in SOC(3) per
    column, multiplier ``(u_0, u_1, u_2)``, and stationarity gives ``A x = y`` with
    ``x_j = -(u_1 + i u_2)``. Complementarity makes ``x_j`` a non-negative multiple
    of ``a_j^* w`` (``sign(x_j) = a_j^* w`` where ``x_j != 0``): w is the dual in the
    ``A^* w in d||x||_1`` convention as it is.
    """
    t0 = time.perf_counter()
    m, n = A.shape
    cplx = bool(np.iscomplexobj(A) or np.iscomplexobj(y))
    if cplx:
        Ah = np.asarray(A, dtype=complex).conj().T  # rows a_j^*
        G = np.zeros((3 * n, 2 * m))
        # Re(a_j^* w) = Re(a_j)^T w_r + Im(a_j)^T w_i; Im(a_j^* w) = Re(a_j)^T w_i - Im(a_j)^T w_r
        G[1::3, :m], G[1::3, m:] = -Ah.real, Ah.imag
        G[2::3, :m], G[2::3, m:] = -Ah.imag, -Ah.real
        b = np.zeros(3 * n)
        b[0::3] = 1.0
        cones: list[Any] = [clarabel.SecondOrderConeT(3)] * n
        q = -np.r_[y.real, y.imag]
    else:
        G = np.vstack([A.T, -A.T])
        b = np.ones(2 * n)
        cones = [clarabel.NonnegativeConeT(2 * n)]
        q = -np.asarray(y, dtype=float)
    Gc = sp.csc_matrix(G)
    Gc.eliminate_zeros()  # a real block of a complex A (Sparco 001's Heaviside) has no Im
    del G
    nv = Gc.shape[1]
    status, v, z, setup, iters, msg = _run(sp.csc_matrix((nv, nv)), q, Gc, b, cones,
                                           settings, t0)
    x = w = None
    if v is not None:
        assert z is not None
        if cplx:
            w = v[:m] + 1j * v[m:]
            x = -(z[1::3] + 1j * z[2::3])
        else:
            w = v
            x = z[:n] - z[n:]
    return SolveOutcome(
        solver=NAME, version=version_of("clarabel"), status=status, x=x, dual=w,
        seconds=time.perf_counter() - t0, setup_seconds=setup, iterations=iters,
        message=f"{msg} (dual)",
    )


class _Rows(NamedTuple):
    cplx: bool
    nx: int      # entries of x in its real embedding
    mr: int      # entries of the residual r
    nvar: int    # of z = (x, t, r)
    Aeq: Any
    beq: np.ndarray
    G: Any
    cones: list[Any]


def _residual_program(A: np.ndarray, y: np.ndarray) -> _Rows:
    """The rows LASSO's and BPDN's programs share, over z = (x (real embedding), t, r):
    ``E x - r = y`` (``r`` the residual ``A x - y``, ``E`` the real embedding of A) and
    the modulus cones ``|x_i| <= t_i``."""
    m, n = A.shape
    cplx = bool(np.iscomplexobj(A) or np.iscomplexobj(y))
    nx = 2 * n if cplx else n
    mr = 2 * m if cplx else m
    nvar = nx + n + mr
    Aeq = sp.hstack([_embed(A), sp.csc_matrix((mr, n)), -sp.identity(mr)]).tocsc()
    beq = np.r_[y.real, y.imag] if cplx else np.asarray(y, dtype=float)
    G, cones = _modulus_rows(n, cplx, nx, nvar)
    return _Rows(cplx, nx, mr, nvar, Aeq, beq, G, cones)


def solve_lasso(
    A: np.ndarray, y: np.ndarray, taus: np.ndarray, settings: TruthSettings
) -> list[SolveOutcome]:
    """``min tau ||x||_1 + 1/2 ||A x - y||^2`` for each tau, by direct Clarabel calls.

    The matrices are assembled once; only ``q`` changes with tau.
    """
    t_build = time.perf_counter()
    n = A.shape[1]
    cplx, nx, mr, nvar, Aeq, beq, G, cones = _residual_program(A, y)
    Ac = sp.vstack([Aeq, G]).tocsc()
    b = np.r_[beq, np.zeros(G.shape[0])]
    P = sp.block_diag([sp.csc_matrix((nx + n, nx + n)), sp.identity(mr)]).tocsc()
    all_cones = [clarabel.ZeroConeT(mr), *cones]
    build = time.perf_counter() - t_build
    out = []
    for tau in taus:
        t0 = time.perf_counter()
        q = np.r_[np.zeros(nx), np.full(n, float(tau)), np.zeros(mr)]
        status, z, _, setup, iters, msg = _run(P, q, Ac, b, all_cones, settings, t0)
        x = None
        if z is not None:
            x = z[:n] + 1j * z[n : 2 * n] if cplx else z[:n]
        out.append(SolveOutcome(
            solver=NAME, version=version_of("clarabel"), status=status, x=x,
            seconds=time.perf_counter() - t0 + build, setup_seconds=setup + build,
            iterations=iters, message=msg,
        ))
        build = 0.0  # charged to the first tau only
    return out


def solve_bpdn(A: np.ndarray, y: np.ndarray, bound: float,
               settings: TruthSettings) -> SolveOutcome:
    """``min ||x||_1 s.t. ||A x - y||_2 <= bound`` (real or complex A) by a direct Clarabel
    call: the residual r a variable, ``(bound, r)`` in one second-order cone."""
    t0 = time.perf_counter()
    n = A.shape[1]
    cplx, nx, mr, nvar, Aeq, beq, G, cones = _residual_program(A, y)
    # s = (bound, r): the first row has no variable, the next ones are -(-r)
    fit = sp.vstack([sp.csc_matrix((1, nvar)),
                     sp.hstack([sp.csc_matrix((mr, nx + n)), -sp.identity(mr)])]).tocsc()
    Ac = sp.vstack([Aeq, G, fit]).tocsc()
    b = np.r_[beq, np.zeros(G.shape[0]), float(bound), np.zeros(mr)]
    q = np.r_[np.zeros(nx), np.ones(n), np.zeros(mr)]
    P = sp.csc_matrix((nvar, nvar))
    status, z, _, setup, iters, msg = _run(
        P, q, Ac, b, [clarabel.ZeroConeT(mr), *cones, clarabel.SecondOrderConeT(mr + 1)],
        settings, t0)
    x = None
    if z is not None:
        x = z[:n] + 1j * z[n : 2 * n] if cplx else z[:n]
    return SolveOutcome(
        solver=NAME, version=version_of("clarabel"), status=status, x=x,
        seconds=time.perf_counter() - t0, setup_seconds=setup, iterations=iters, message=msg,
    )
