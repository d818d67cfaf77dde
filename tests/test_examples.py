"""The examples of docs/own-solver.md, run as a user runs them (examples/ on sys.path):
each reaches the certified LASSO solution, with the products it is charged checked by
hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import benchharness as bh

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture
def examples(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))


@pytest.fixture(scope="module")
def lasso_case():
    p = bh.instances.make("gaussian", seed=4, m=50, n=150, k=5)
    tau = float(p.tau(0.1))
    (truth,) = bh.truth.lasso(p, [tau])
    assert truth.status == "certified"
    return p, tau, truth.x


def _rel(x, ref):
    return float(np.linalg.norm(x - ref) / np.linalg.norm(ref))


def test_admm_reaches_the_lasso_truth_and_pays_for_its_set_up(examples, lasso_case):
    from admm_lasso import admm_lasso

    p, tau, x = lasso_case
    t = bh.solve(p, admm_lasso, tau=tau, max_iter=5000, tol=0)
    assert t.status == "converged" and t.info["claims_converged"] is True
    assert _rel(t.x, x) < 1e-6
    # A A^H from 2m products, A^H y one, then A q and A^H w every iteration
    assert t.products == 2 * p.m + 1 + 2 * t.iterations


def test_coordinate_descent_declares_its_products(examples, lasso_case):
    from coordinate_descent import coordinate_descent

    p, tau, x = lasso_case
    t = bh.solve(p, coordinate_descent, tau=tau, max_iter=5000, tol=1e-12,
                 references={"x_lasso": x[:, None]})
    assert t.status == "converged" and _rel(t.x, x) < 1e-8
    assert t.products == 2 * t.iterations
    # its residual handed with each iterate is the history's: checked against A x
    np.testing.assert_allclose(t.history["residual"].iloc[-1],
                               np.linalg.norm(p.y - p.A @ t.x) / np.linalg.norm(p.y),
                               rtol=1e-10)
    assert 0 < t.first_reached["x_lasso"][1e-6] <= t.iterations


def test_the_examples_run_from_a_case_file(examples, tmp_path, monkeypatch):
    from benchharness.cli import main

    monkeypatch.setenv("PYTHONPATH", str(EXAMPLES))
    monkeypatch.setenv("BENCHHARNESS_CACHE", str(tmp_path / "cache"))
    case = tmp_path / "mine.toml"
    case.write_text('''
seeds = 1
beta = [0.0]
max_iter = 3000
tol = 1e-10

[[instances]]
family = "gaussian"
m = 30
n = 90
k = 4

[algorithms."admm_lasso:admm_lasso"]
alpha = [0.1]

[algorithms."coordinate_descent:coordinate_descent"]
alpha = [0.1]
''')
    assert main(["run", str(case), "--out", str(tmp_path / "run")]) == 0
    df = bh.load(tmp_path / "run")
    assert df["solved"].all() and df["claim_held"].notna().all() and df["claim_held"].all()
    assert (df["products"] > 0).all()
