"""Shared fixtures. ``make_row`` builds a complete, schema-conforming result row by hand;
``small_case`` is the TOML of a case that runs in seconds, and ``values`` the part of a
results table two runs of one case must agree on.

The whole session runs with one BLAS thread: the test matrices are small (at most
100 x 1681 dense), where threads only add overhead, and on a loaded two-core machine
OpenBLAS's spinning threads made folders several times slower (tests/instances: 120 s
against 23 s). Results do not depend on it beyond round-off.

No test reads or writes a user's truth cache: the session's ``BENCHHARNESS_CACHE`` and
``XDG_CACHE_HOME`` (where the per-user cache lives without it) are folders of the
session's own temporary directory, set before the first test and restored after the last.
"""

from __future__ import annotations

import math

import pytest
from threadpoolctl import threadpool_limits

from benchharness.schema import (
    BUDGETS,
    EPSILONS,
    RESULT_COLUMNS,
    budget_col,
    iters_bpdn_col,
    iters_own_col,
    iters_true_col,
    products_own_col,
)
from benchharness.truth.cache import CACHE_ENV


@pytest.fixture(autouse=True, scope="session")
def _session_cache(tmp_path_factory):
    """The truth cache of the whole session: a temporary folder, never the user's."""
    root = tmp_path_factory.mktemp("cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(CACHE_ENV, str(root / "truths"))
        mp.setenv("XDG_CACHE_HOME", str(root / "xdg"))
        yield root


@pytest.fixture(autouse=True, scope="session")
def _one_blas_thread():
    with threadpool_limits(limits=1, user_api="blas"):
        yield


SMALL_CASE = """
seeds = 2
beta = [0.0, 0.05]
max_iter = 300

[[instances]]
family = "gaussian"
m = 20
n = 50
k = 3

[algorithms.gelma]
alpha = [2, 20]

[algorithms.ista]
alpha = [0.05, 0.2]

[algorithms.fista]
alpha = [0.05, 0.2]
"""

#: Columns that measure time: they differ from run to run by nature.
TIMING = ["seconds_algorithm", "seconds_truth", "seconds_per_iter"]


@pytest.fixture(scope="session")
def small_case() -> str:
    """A case's TOML: 2 seeds x 2 noise levels of one Gaussian 20 x 50 (3-sparse), with
    GeLMA, ISTA and FISTA at two alphas each -- 4 problems, 24 cells, seconds to run.

    Variants are this text edited (``str.replace``), so that what they change shows.
    """
    return SMALL_CASE


@pytest.fixture(scope="session")
def values():
    """``values(df)``: a results table without its timing columns and the run's name, in
    cell-id order -- what two runs of one case must agree on, whatever ran them."""

    def strip(df):
        return df.drop(columns=[*TIMING, "run"]).sort_values("cell_id").reset_index(drop=True)

    return strip


def _default_row() -> dict:
    row = {
        "run": "hand-run",
        "case": "hand",
        "cell_id": "c0",
        "family": "gaussian",
        "instance": "gaussian[m=20,n=50]",
        "params": '{"m": 20, "n": 50}',
        "m": 20,
        "n": 50,
        "is_complex": False,
        "seed": 0,
        "beta": 0.0,
        "algorithm": "gelma",
        "settings": "",
        "alpha": 2.0,
        "tau": 3.0,
        "own_truth": "x_bp",
        "has_x_true": True,
        "has_x_bp": True,
        "has_x_lasso": False,
        "err_x_true": 1e-9,
        "err_x_bp": 1e-9,
        "err_x_lasso": math.nan,
        "err_own": 1e-9,
        "err_own_inf": 1e-9,
        "residual": 1e-10,
        "l1_norm": 5.0,
        "bp_lower_bound": 5.0 - 1e-9,
        "bp_gap": 2e-10,
        "objective": 5.0,
        "objective_own_truth": 5.0,
        "support_threshold": 1e-3,
        "true_support": 5,
        "found": 5,
        "missed": 0,
        "ghosts": 0,
        "exact_support": True,
        "solved": True,
        "solved_threshold": 1e-4,
        "claim_held": True,
        "iterations": 500,
        "max_iter": 1000,
        "status": "converged",
        "bp_status": "certified",
        "lasso_status": "not_computed",
        "bpdn_status": "not_computed",
        "truth_status": "certified",
        "truth_error": "",
        "seconds_algorithm": 0.01,
        "seconds_truth": 0.2,
        "seconds_per_iter": 2e-5,
        "error": "",
    }
    row["products"] = 1000
    row.update(sigma=float("nan"), has_x_bpdn=False, err_x_bpdn=float("nan"),  # noise-free
               min_err_x_bpdn=float("nan"), iter_min_err_x_bpdn=float("nan"))
    row.update({iters_bpdn_col(e): float("nan") for e in EPSILONS})
    for i, e in enumerate(EPSILONS):
        row[iters_own_col(e)] = float(50 * (i + 1))
        row[products_own_col(e)] = float(100 * (i + 1))
        row[iters_true_col(e)] = float(50 * (i + 1))
    for b in BUDGETS:
        row[budget_col(b)] = 1e-9
    assert set(row) == set(RESULT_COLUMNS)
    return row


@pytest.fixture
def make_row():
    """``make_row(**overrides) -> dict``: one complete result row with known values."""

    def make(**overrides):
        row = _default_row()
        unknown = set(overrides) - set(row)
        assert not unknown, f"not result columns: {unknown}"
        row.update(overrides)
        return row

    return make
