"""The batch owns the live columns' state: the built-ins, written as their papers' lines,
give the iterates of the implementation before (stored), bit for bit."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from .reference_cases import CASES, METHODS, problem

STORED = Path(__file__).parent / "data" / "iterates_before_live_state.npz"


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
        np.testing.assert_array_equal(t.x, ref[key + "|x"])
        np.testing.assert_array_equal(t.history["err_x_true"].to_numpy(), ref[key + "|err"])
        np.testing.assert_array_equal(t.history["objective"].to_numpy(),
                                      ref[key + "|objective"])


@pytest.mark.parametrize("restart", ["gradient", "function"])
def test_the_example_plugin_rewritten_agrees_with_its_old_style_version(restart, monkeypatch,
                                                                        gaussian):
    """examples/fista_restart.py (the batch's loop) against its old-style version (its own
    loop, observe and subsetting, still a valid plugin): the same traces to round-off
    (only the first gradient, the kept A^* y, may differ by an ulp; once F settles, a
    function restart compares round-off, so the counts are compared before that)."""
    import benchharness as bh

    examples = Path(__file__).resolve().parents[2] / "examples"
    monkeypatch.syspath_prepend(str(examples))
    p = gaussian.problem
    alphas = [0.02, 0.2, 1.2]  # none settled by iteration 60, where restarts compare noise
    new = bh.solve(p, "fista_restart:fista_restart", alpha=alphas, max_iter=60, tol=0,
                   restart=restart)
    old = bh.solve(p, f"{__package__}.old_style_fista_restart:fista_restart", alpha=alphas,
                   max_iter=60, tol=0, restart=restart)
    for a, b in zip(new, old, strict=True):
        assert a.status == b.status and a.iterations == b.iterations
        np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-10 * np.abs(b.x).max(initial=1))
        assert a.info["restarts"] == b.info["restarts"] >= (1 if a.alpha < 1 else 0)
        assert a.products == b.products  # counted for both, the old one by the call site
