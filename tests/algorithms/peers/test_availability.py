"""A missing package makes a peer's cells ``unavailable``; complex data for a real-only
peer makes them ``unsupported``: one line each, through the API and the runner."""

from __future__ import annotations

import builtins

import pytest

import benchharness as bh
from benchharness.algorithms.peers import PEER_NAMES
from benchharness.errors import MethodUnavailable, UnsupportedProblem

PACKAGES = {"spgl1_bp": "spgl1", "spgl1_lasso": "spgl1", "spgl1_bpdn": "spgl1",
            "sklearn_lasso": "sklearn",
            "sklearn_lars": "sklearn", "skglm_lasso": "skglm", "celer_lasso": "celer",
            "pyproximal_fista": "pyproximal",
            "pyproximal_admm": "pyproximal"}


@pytest.fixture
def hide(monkeypatch):
    """``hide(pkg)``: importing ``pkg`` (or a submodule) fails as if it were not installed."""

    def hide(pkg):
        real = builtins.__import__

        def fake(name, *args, **kwargs):
            if name == pkg or name.startswith(pkg + "."):
                raise ModuleNotFoundError(f"No module named {name!r}")
            return real(name, *args, **kwargs)

        monkeypatch.setattr(builtins, "__import__", fake)
        for mod in [m for m in __import__("sys").modules if m == pkg or m.startswith(pkg + ".")]:
            monkeypatch.delitem(__import__("sys").modules, mod)

    return hide


def test_every_peer_is_registered():
    assert set(PEER_NAMES) == set(PACKAGES)
    for name in PEER_NAMES:
        assert bh.algorithms.get(name).name == name


@pytest.mark.parametrize("name", sorted(PACKAGES))
def test_missing_package_is_unavailable_naming_the_extra(name, hide, bp_real):
    hide(PACKAGES[name])
    bound = {"sigma": 0.0} if bh.algorithms.get(name).solves == "bpdn" else {}
    with pytest.raises(MethodUnavailable) as info:
        bh.solve(bp_real, name, alpha=0.5, max_iter=5, **bound)
    text = str(info.value)
    assert "\n" not in text and "benchharness[peers]" in text and PACKAGES[name] in text
    assert info.value.status == "unavailable"


@pytest.mark.parametrize("name", ["sklearn_lasso", "sklearn_lars", "skglm_lasso",
                                  "celer_lasso"])
def test_real_only_peers_refuse_complex_data(name, bp_complex):
    with pytest.raises(UnsupportedProblem) as info:
        bh.solve(bp_complex, name, alpha=0.5, max_iter=5)
    assert "\n" not in str(info.value) and "complex" in str(info.value)
    assert info.value.status == "unsupported"


CASE = """
seeds = 1
max_iter = 50
[truth]
time_limit = 60.0
[[instances]]
family = "certified"
m = 20
n = 60
k = 3
complex = true
[algorithms.sklearn_lasso]
alpha = [0.2]
[algorithms.spgl1_bp]
alpha = [1.0]
"""


def test_runner_writes_the_two_statuses(tmp_path, hide, monkeypatch):
    from benchharness.case import parse_case
    from benchharness.runner import RunOptions, run_case
    from benchharness.store import RunFolder

    monkeypatch.setenv("BENCHHARNESS_CACHE", str(tmp_path / "cache"))
    hide("spgl1")
    case = parse_case(CASE, name="peers_status", source="peers_status.toml", base_dir=".")
    folder = RunFolder(tmp_path / "run")
    run_case(case, folder, RunOptions())
    df = folder.read_results() if hasattr(folder, "read_results") else None
    if df is None:
        import pandas as pd

        df = pd.read_parquet(folder.path / "results.parquet")
    status = dict(zip(df["algorithm"].astype(str), df["status"].astype(str), strict=True))
    assert status == {"sklearn_lasso": "unsupported", "spgl1_bp": "unavailable"}
    errors = dict(zip(df["algorithm"].astype(str), df["error"].astype(str), strict=True))
    assert "complex" in errors["sklearn_lasso"] and "benchharness[peers]" in errors["spgl1_bp"]
