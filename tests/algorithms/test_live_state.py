"""The batch owns the live columns' state: the built-ins, written as their papers' lines,
give the iterates of the implementations before (stored): bit for bit, and GeLMA's
support rule to round-off."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from .reference_cases import CASES, METHODS, problem

STORED = Path(__file__).parent / "data" / "iterates_before_live_state.npz"

#: GeLMA's support rule is stored from the implementation before this series (its steps
#: redone after a grown E, by a one-column product): the look-ahead takes the same steps
#: from the batched product, equal to round-off. The other methods are stored from the
#: implementation just before the batch owned the live state: bit for bit.
ROUND_OFF = ("gelma", "gelma_backoff")


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("method", METHODS)
def test_iterates_are_those_stored_before_the_change(case, method):
    ref = np.load(STORED)
    p = problem(case)
    fn, settings = METHODS[method]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        traces = fn(p, p.tau(np.array([0.05, 0.4, 1.5])), max_iter=80, tol=1e-7, **settings)
    for j, t in enumerate(traces):
        key = f"{case}|{method}|{j}"
        assert t.iterations == int(ref[key + "|iterations"])
        assert t.status == str(ref[key + "|status"])
        if method in ROUND_OFF:
            x = ref[key + "|x"]
            np.testing.assert_allclose(t.x, x, rtol=0, atol=1e-13 * np.abs(x).max())
            np.testing.assert_allclose(t.history["err_x_true"], ref[key + "|err"], rtol=1e-8,
                                       atol=1e-14)
            continue
        np.testing.assert_array_equal(t.x, ref[key + "|x"])
        # the history measures the same iterates; its sums may run in another order
        np.testing.assert_allclose(t.history["err_x_true"], ref[key + "|err"], rtol=1e-13)
        np.testing.assert_allclose(t.history["objective"], ref[key + "|objective"],
                                   rtol=1e-13)


@pytest.mark.parametrize("restart", ["gradient", "function"])
def test_the_rewritten_example_plugin_gives_its_stored_iterates(restart, monkeypatch):
    """examples/fista_restart.py, rewritten the batch's way, against its traces stored
    from the version before (its own loop): the same to round-off (the first gradient is
    now the kept A^* y, an ulp from the old batched product)."""
    import benchharness as bh

    ref = np.load(STORED)
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[2] / "examples"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = bh.instances.make("gaussian", seed=0, m=60, n=200, k=6)
    traces = bh.solve(p, "fista_restart:fista_restart", alpha=[0.02, 0.2, 1.2], max_iter=60,
                      tol=0, restart=restart)
    for j, t in enumerate(traces):
        key = f"example|{restart}|{j}"
        assert t.iterations == int(ref[key + "|iterations"])
        assert t.info["restarts"] == int(ref[key + "|restarts"])
        x = ref[key + "|x"]
        np.testing.assert_allclose(t.x, x, rtol=0, atol=1e-12 * max(np.abs(x).max(), 1.0))


@pytest.mark.parametrize("case", CASES)
def test_an_old_style_plugin_still_runs_and_matches_the_builtin(case):
    """The old plugin contract (own loop, observe, subsetting, problem products) keeps
    working through bh.solve: the built-in ISTA's traces bit for bit, products counted."""
    import benchharness as bh

    p = problem(case)
    alphas = [0.05, 0.4, 1.5]
    old = bh.solve(p, f"{__package__}.old_style_ista:old_style_ista", alpha=alphas,
                   max_iter=80, tol=1e-7)
    new = bh.solve(p, "ista", alpha=alphas, max_iter=80, tol=1e-7)
    for a, b in zip(old, new, strict=True):
        assert (a.iterations, a.status) == (b.iterations, b.status)
        np.testing.assert_array_equal(a.x, b.x)
        assert a.products == b.products == 2 * b.iterations
        assert a.info["written"] == "old style"
