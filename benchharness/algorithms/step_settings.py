"""The tuned numbers of GeLMA's support rule, in one frozen object.

Every field says what it does and where its value was measured, so that a change is
a change of one field here, measured again by the same benchmark or test. The three
parts of the rule read them: the ``||A_E||`` oracle (:mod:`.support_norm`), the step
rule (:mod:`.support_step`) and the back-off watcher (:mod:`.backoff`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .fused import FUSED_MIN_ROWS

__all__ = ["SupportSettings", "SETTINGS"]


@dataclass(frozen=True)
class SupportSettings:
    """The support rule's constants (see the module notes)."""

    # -- the step rule (support_step) ----------------------------------------------------
    #: Fraction of the stability bound on E the rule aims at. Below the whole-matrix
    #: rule's 0.9 because E is exact, not an upper bound, and because it tames the
    #: overshoot when x enters after the multiplier has accumulated (alpha >= 1): at 0.9
    #: the error to x_true peaked at 1.50 on noisy Gaussian data, at 0.8 at 1.36, for
    #: 1-7 % more iterations (``test_support_step.py::test_noisy_data_never_blow_up``).
    margin: float = 0.8

    #: Iterations over which an unchanged support counts as settled (E becomes it).
    #: Measured with the rule's introduction over ``benchmarks/bench_gelma_step.py``.
    settle: int = 10

    #: dt at the knots of ``log10(alpha)``: the best dt of the grid {0.25, 0.5, 0.75,
    #: 0.9} at alpha = 0.5, 2, 20 and 200 over the families of
    #: ``benchmarks/bench_gelma_step.py``; on every complex instance the best dt at
    #: alpha = 2 and 20 was a knot above that of every real one.
    dt_values: tuple[float, ...] = (0.5, 0.5, 0.75, 0.9)
    dt_knots_real: tuple[float, ...] = (0.0, math.log10(2.0), math.log10(20.0),
                                        math.log10(200.0))
    dt_knots_complex: tuple[float, ...] = (-1.0, 0.0, math.log10(2.0), math.log10(20.0))

    #: Relative slack of the look-ahead test ``|g_i| > tau (1 - rtol)``: far above the
    #: few ulps by which the rounding of ``mu g_i`` and ``mu tau`` can move the
    #: threshold's test (``test_support_step.py::test_e_holds_every_iterate...``).
    lookahead_rtol: float = 1e-12

    #: A column whose E grows takes in every row with ``|g_i| > tau (1 - ahead)``, not
    #: only those the step brings in: the rows near tau are those of the next growths,
    #: each of which costs a norm estimate. From ``ahead_min_rows`` unknowns on, where
    #: the columns are incoherent and ``||A_E||`` barely depends on a few more of them.
    #: ``benchmarks/bench_algorithms.py`` section 1c (2·10^4 x 10^5 partial DCT, k = 500,
    #: alpha = 2): growths of E in 60 iterations 54 (ahead 0) -> 11 (0.2) -> 4 (0.5);
    #: iterations to 1e-2, 1e-4, 1e-6 of x_true at k = 100 and 500, alpha 0.5-20, over
    #: 3000 iterations the same as with ahead 0.
    ahead: float = 0.5
    ahead_min_rows: int = FUSED_MIN_ROWS

    #: The transforms' round-off in the look-ahead's drift bound, relative to
    #: ``||A|| ||W||``: an FFT of length n rounds to about ``log2(n)`` eps, far below.
    drift_roundoff: float = 1e-12

    # -- the bound between exact estimates (support_step, support_norm) -------------------
    #: A grown E is sized by the upper bound of :meth:`.SupportNorm.bound` while its
    #: square stays within this fraction of the last exact ``||A_E||^2`` (the step is
    #: then at most this fraction below the exact rule's); past it, E is estimated
    #: exactly. 0.1 with the bound's Frobenius cross term of earlier versions; 0.25 with
    #: the exact cross term, whose bound is within a few per cent of the exact value
    #: when E grows by a quarter (``test_support_norm.py::test_the_block_bound...``):
    #: section 1c of ``benchmarks/bench_algorithms.py``, 42 exact estimates and 12
    #: bounds in 60 iterations -> 2 and 2 (with ``ahead``).
    reestimate: float = 0.25

    #: More new columns than this since the last exact estimate: estimate exactly (the
    #: bound's own eigenvalue problems are of this size).
    bound_new_max: int = 256

    #: The bound stands in for the exact ``||A_E||`` only once E has this many columns:
    #: below, the exact eigenvalue problem costs less than a product at the sizes where
    #: it matters and the iterates of small problems are the exact rule's; with the
    #: bound everywhere the worst ratio of ``bench_gelma_step.py`` went 1.31 -> 1.47.
    bound_min_support: int = 256

    # -- the ||A_E|| oracle (support_norm) --------------------------------------------
    #: Relative residual of the Lanczos top eigenvalue of large Gram blocks; from
    #: ``bound_min_support`` columns on (10^5 x 10^6 of ``bench_algorithms.py``: an exact
    #: estimate at |E| ~ 450, 15 -> 6 ms against the dense eigenvalues).
    lanczos_rtol: float = 1e-8

    #: Entries kept for the exact ``||A_E||``, at most: of the columns met (m x |K|) and
    #: of their Gram matrix (|K|^2): 400 MB each (memory, not speed).
    kept_entries: int = 50_000_000

    #: The power iteration of operators without a Gram matrix: steps, relative change
    #: at which it stops, and the inflation of its value (it approaches from below):
    #: ``test_support_norm.py::test_support_norm_is_the_svd...`` (within 3 % of the SVD).
    power_steps: int = 30
    power_rtol: float = 1e-3
    power_inflation: float = 1.02

    # -- the back-off watcher (backoff) -----------------------------------------------
    #: Iterations per back-off window (the state is saved at the end of each).
    window: int = 25

    #: A relative residual above this is a blow-up (GeLMA's overshoot stays below ~2 on
    #: the noisy instances of ``test_noisy_data_never_blow_up``).
    blowup: float = 10.0

    #: Factor applied to the margin at each back-off.
    backoff: float = 0.5

    #: Iterations at the end of each window at which the step's reversals are sampled.
    flip_samples: int = 4

    #: Reversal test: mean cosine between successive sampled steps below this, mean
    #: length ratio at least ``flip_shrink``, and the window's largest residual above
    #: ``flip_residual`` of the last window's. At dt = 0.9 and margin 0.8 a stable mode
    #: turns by 122 degrees (cosine -0.53) but shrinks (modulus 0.84): the length test
    #: tells it apart (no false back-off at the default over ``bench_gelma_step.py``).
    flip_cosine: float = -0.5
    flip_shrink: float = 0.97
    flip_residual: float = 0.7

    #: Growth test: the window's largest residual above this factor of the last one,
    #: twice in a row.
    growth_factor: float = 2.0

    #: Relative residual below which a column counts as converged for the back-off's
    #: tests: at round-off level steps and residuals are noise.
    floor: float = 1e-9

    # -- the large-problem fast paths (one switch) ------------------------------------
    #: The look-ahead's compiled pass with its drift bound and the back-off's steps on
    #: the rows met instead of over n: the same iterates as the plain path
    #: (``test_support_step.py::test_fast_paths_give_the_plain_paths_iterates``).
    #: None: on from ``fast_min_rows`` rows of x on; True / False: always / never.
    fast_paths: bool | None = None
    fast_min_rows: int = FUSED_MIN_ROWS

    def fast(self, n: int) -> bool:
        """Whether a problem with n unknowns takes the fast paths."""
        return n >= self.fast_min_rows if self.fast_paths is None else self.fast_paths


#: The settings GeLMA's default step uses.
SETTINGS = SupportSettings()
