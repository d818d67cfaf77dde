"""``Truth``: an exact reference solution and the evidence that it is one."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ..vocabulary import TruthStatus

__all__ = ["Truth", "TRUTH_STATUSES", "TruthStatus"]

#: Canonical statuses, best first (:class:`~benchharness.vocabulary.TruthStatus`; each
#: member equals its old string). Only ``certified`` is a truth to measure against
#: without a caveat; every other status travels with the rows that use it.
TRUTH_STATUSES: tuple[TruthStatus, ...] = tuple(TruthStatus)


@dataclass(frozen=True, eq=False)
class Truth:
    """The exact solution of BP (``kind='bp'``), of LASSO at ``tau`` (``kind='lasso'``) or
    of BPDN at ``sigma`` (``kind='bpdn'``; ``tau`` is then the LASSO tau at which x solves
    the LASSO, ``||A^*(y - A x)||_inf``).

    ``x`` is None when no solution was found; then ``objective`` is ``inf``.
    ``certificate`` holds the optimality-check residuals by name (all floats):
    for BP ``primal_residual``, ``dual_infeasibility`` (``||A^* w||_inf - 1``),
    ``sign_residual``, ``duality_gap`` (relative), ``lower_bound``,
    ``off_support_max`` (``max |(A^* w)_i|`` off the support; < 1 for uniqueness),
    ``support_size``; for LASSO ``kkt_residual`` (relative), ``duality_gap``
    (relative, certified), ``off_support_max`` (``max |g_i| / tau``), ``support_size``.
    Definitions: :mod:`benchharness.truth.bp_certificate`,
    :mod:`benchharness.truth.lasso_certificate`.

    ``seconds`` and ``second_seconds`` are the two solvers' wall times (the primary's
    includes CVXPY's canonicalization). ``info`` records how the truth was made, all
    JSON values: the conditioning (``norm_A``, ``scale_A``, ``scale_x``, ``rank``,
    ``rows``, ``compressed``, ``compressed_rows``, ``range_residual``), timings
    (``conditioning_seconds``, ``canonicalize_seconds``, ``solve_seconds``,
    ``certificate_seconds``), ``primary_iterations``, ``primary_status`` and
    ``second_status``, the distances ``primary_to_truth`` and ``second_to_truth``,
    ``unique``, for BP ``certificate_method`` (where the dual came from), for column
    generation ``working_set``, ``working_set_rounds``, ``working_set_end`` (how the
    restricted-solve loop ended: :data:`~benchharness.truth.restricted.END_REASONS`),
    ``compression`` (BP, LASSO, BPDN: how the final working set's rows were compressed,
    ``qr`` of the dense block or ``gram`` through an operator's closed-form Gram matrix),
    ``feasibility_rounds``, ``restricted_forms``, ``pricing_duals``, ``initial``,
    ``max_violation`` (``||A^* w||_inf - 1`` of the final restricted dual) and
    ``cg_lower_bound`` (its weak-duality bound), for LASSO ``tau_scaled``,
    ``working_set`` (columns the solvers saw), ``working_set_rounds`` and ``operator``;
    for BPDN ``sigma``, ``sigma_scaled`` and the certificate's ``sigma_residual``
    (``| ||y - A x|| - sigma | / sigma``) and ``tau``.
    """

    kind: Literal["bp", "lasso", "bpdn"]
    x: np.ndarray | None
    objective: float
    status: TruthStatus
    tau: float | None = None
    solver: str = ""
    solver_version: str = ""
    seconds: float = float("nan")
    second_solver: str = ""
    second_solver_version: str = ""
    second_seconds: float = float("nan")
    # raw primary vs second: ||x1 - x2|| / max(||x1||, ||x2||, ||y|| / ||A||_2)
    solver_distance: float = float("nan")
    certificate: dict[str, float] = field(default_factory=dict)
    message: str = ""
    info: dict[str, Any] = field(default_factory=dict)  # scaling, compression rank, ...

    def __post_init__(self) -> None:
        # a status read back from a cache entry is a plain string: one type everywhere,
        # and an unknown word is refused here rather than reported as a status
        object.__setattr__(self, "status", TruthStatus(self.status))

    @property
    def sigma(self) -> float | None:
        """BPDN's bound on ``||A x - y||`` (``info["sigma"]``); None for BP and LASSO."""
        value = self.info.get("sigma") if self.kind == "bpdn" else None
        return None if value is None else float(value)

    @property
    def ok(self) -> bool:
        """True only for a certified truth."""
        return self.status is TruthStatus.CERTIFIED

    @property
    def found(self) -> bool:
        return self.x is not None
