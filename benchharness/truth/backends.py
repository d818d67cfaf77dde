"""Which solvers exist for which truth, as explicit tables in a stated order.

The primary is CVXPY + Clarabel. The second solver must differ in algorithm or at
least in formulation path; ``"auto"`` picks the first entry of :data:`SECOND` that
fits the problem:

==============  ==========================  ==========================================
problem         second solver (``auto``)    why
==============  ==========================  ==========================================
real BP         ``highs`` (simplex, LP)     different algorithm; exact vertex
                ``lars`` (homotopy)         ``auto`` under column generation: a pivoting
                                            path, cheap for sparse solutions
complex BP      ``clarabel`` (direct SOCP)  no complex LP solver; own canonicalization
real LASSO      ``osqp`` (ADMM + polish)    different algorithm; exact after polishing
complex LASSO   ``clarabel`` (direct SOCP)  as complex BP
==============  ==========================  ==========================================
"""

from __future__ import annotations

from ..errors import InvalidParameter

__all__ = ["PRIMARY", "SECOND", "resolve_primary", "resolve_second"]

#: Primary solvers by name.
PRIMARY: dict[str, str] = {"clarabel": "CVXPY + Clarabel (interior point)"}

#: Second solvers by name -> the (kind, is_complex) they handle, in ``auto`` order.
SECOND: dict[str, tuple[tuple[str, bool], ...]] = {
    "highs": (("bp", False),),
    "osqp": (("lasso", False),),
    "clarabel": (("bp", False), ("bp", True), ("lasso", False), ("lasso", True)),
    "lars": (("bp", False),),
}


def resolve_primary(name: str) -> str:
    if name not in PRIMARY:
        raise InvalidParameter(
            f"unknown truth solver {name!r}; available: {', '.join(PRIMARY)}"
        )
    return name


def resolve_second(name: str, kind: str, is_complex: bool) -> str:
    """The second solver's name for this problem (``auto`` -> the table's choice)."""
    fits = [s for s, handles in SECOND.items() if (kind, is_complex) in handles]
    if name == "auto":
        return fits[0]
    if name not in SECOND:
        raise InvalidParameter(
            f"unknown second solver {name!r}; available: auto, {', '.join(SECOND)}"
        )
    if name not in fits:
        what = f"{'complex' if is_complex else 'real'} {'BP' if kind == 'bp' else 'LASSO'}"
        raise InvalidParameter(
            f"second solver {name!r} cannot solve {what}; use one of: {', '.join(fits)}"
        )
    return name
