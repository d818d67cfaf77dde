"""The registry: built-ins in order, plugins by "module:function" and by entry point."""

from __future__ import annotations

from importlib.metadata import EntryPoint
from pathlib import Path

import numpy as np
import pytest

import benchharness as bh
from benchharness.algorithms import registry
from benchharness.errors import InvalidParameter, UnknownAlgorithm

from .conftest import rel

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_builtins_in_the_stated_order_with_what_they_solve():
    assert bh.algorithms.available()[:3] == ["gelma", "ista", "fista"]
    assert [bh.algorithms.get(n).solves for n in ("gelma", "ista", "fista")] == [
        "bp", "lasso", "lasso"]
    spec = bh.algorithms.get("gelma")
    assert spec.function is bh.algorithms.gelma
    assert spec.settings == {"dt": None, "scale": None, "step_rule": None, "margin": None}
    assert bh.algorithms.get("fista").settings == {"step": None}
    assert "GeLMA" in spec.summary


def test_unknown_name_says_what_is_available():
    with pytest.raises(UnknownAlgorithm, match="unknown algorithm 'fist'; available: gelma, "
                                               "ista, fista"):
        bh.algorithms.get("fist")


@pytest.mark.parametrize("ref, message", [
    ("no_such_module_xyz:fn", "cannot import module 'no_such_module_xyz'"),
    ("math:no_such_function", "has no 'no_such_function'"),
    ("math:sqrt", "does not have the common signature"),
    ("math:", "must be 'module:function'"),
    ("math:pi", "is not a function"),
])
def test_bad_plugin_references_raise_unknown_algorithm(ref, message):
    with pytest.raises(UnknownAlgorithm, match=message):
        bh.algorithms.get(ref)


def test_unknown_setting_is_refused_with_the_settings_listed():
    with pytest.raises(InvalidParameter,
                       match="no setting 'dtt'; its settings: dt, scale, step_rule, margin"):
        bh.algorithms.get("gelma").check_settings({"dtt": 0.5})


def test_example_plugin_loads_by_reference_and_reaches_the_lasso_truth(monkeypatch, gaussian):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    spec = bh.algorithms.get("fista_restart:fista_restart")
    assert spec.name == "fista_restart:fista_restart"
    assert spec.solves == "lasso"
    assert spec.settings == {"restart": "gradient"}
    assert spec.summary.startswith("FISTA with adaptive restart")
    p = gaussian.problem
    taus = p.tau(np.asarray(gaussian.alphas))
    plain = bh.algorithms.fista(p, taus, max_iter=3000, tol=0,
                                references={"x_lasso": gaussian.x_lasso})
    for restart in ("gradient", "function"):
        traces = spec.function(p, taus, max_iter=3000, tol=1e-13,
                               references={"x_lasso": gaussian.x_lasso}, restart=restart)
        for j, (t, f) in enumerate(zip(traces, plain, strict=True)):
            assert rel(t.x, gaussian.x_lasso[:, j]) <= 1e-6
            # restart never needs more iterations than plain FISTA here (measured 2-4x fewer)
            assert t.first_reached["x_lasso"][1e-6] <= f.first_reached["x_lasso"][1e-6]
        assert sum(t.info["restarts"] for t in traces) > 0


def test_plugin_without_solves_attribute_defaults_to_lasso(monkeypatch, tmp_path):
    (tmp_path / "my_plugin.py").write_text(
        "def method(problem, taus, *, max_iter=10, tol=0.0, references=None):\n"
        "    '''My method.'''\n"
        "    return []\n"
        "def bad(problem, taus, *, max_iter=10, tol=0.0, references=None):\n"
        "    return []\n"
        "bad.solves = 'qp'\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    spec = bh.algorithms.get("my_plugin:method")
    assert spec.solves == registry.PLUGIN_DEFAULT_SOLVES == "lasso"
    assert spec.summary == "My method."
    with pytest.raises(UnknownAlgorithm, match="solves='qp'"):
        bh.algorithms.get("my_plugin:bad")


def test_a_bpdn_plugin_must_take_sigma_and_is_given_it(monkeypatch, tmp_path):
    (tmp_path / "my_bpdn.py").write_text(
        "from benchharness.algorithms.peers.spgl1_bpdn import spgl1_bpdn\n"
        "def no_sigma(problem, taus, *, max_iter=10, tol=0.0, references=None):\n"
        "    return []\n"
        "no_sigma.solves = 'bpdn'\n"
        "def wrapped(problem, taus, *, sigma, max_iter=10, tol=0.0, references=None):\n"
        "    \"\"\"spgl1_bpdn again.\"\"\"\n"
        "    return spgl1_bpdn(problem, taus, sigma=sigma, max_iter=max_iter,\n"
        "                      references=references)\n"
        "wrapped.solves = 'bpdn'\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(UnknownAlgorithm, match=r"references=None, sigma, \*\*settings"):
        bh.algorithms.get("my_bpdn:no_sigma")
    spec = bh.algorithms.get("my_bpdn:wrapped")
    assert spec.solves == "bpdn" and "sigma" not in spec.settings
    p = bh.instances.make("gaussian", seed=0, m=20, n=60, k=2, beta=0.05)
    sigma = 0.5 * float(np.linalg.norm(p.y))
    [t] = spec.run(p, p.tau([1.0]), max_iter=2000, tol=0.0, sigma=sigma)
    assert t.info["sigma"] == sigma
    assert np.linalg.norm(p.y - p.A @ t.x) == pytest.approx(sigma, rel=1e-3)


def test_entry_point_group_is_listed_and_loaded(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLES))
    eps = [EntryPoint(name="restart", value="fista_restart:fista_restart",
                      group=registry.ENTRY_POINT_GROUP),
           EntryPoint(name="fista", value="fista_restart:fista_restart",
                      group=registry.ENTRY_POINT_GROUP)]
    monkeypatch.setattr(registry, "entry_points",
                        lambda group: [e for e in eps if e.group == group])
    assert bh.algorithms.available() == [*bh.algorithms.registry.REGISTRY, "restart"]
    spec = bh.algorithms.get("restart")
    assert spec.name == "restart" and spec.solves == "lasso"
    assert bh.algorithms.get("fista").function is bh.algorithms.fista  # built-ins win


def test_entry_point_that_fails_to_load_is_reported(monkeypatch):
    ep = EntryPoint(name="broken", value="no_such_module_xyz:fn",
                    group=registry.ENTRY_POINT_GROUP)
    monkeypatch.setattr(registry, "entry_points", lambda group: [ep])
    with pytest.raises(UnknownAlgorithm, match="cannot load algorithm 'broken'"):
        bh.algorithms.get("broken")
