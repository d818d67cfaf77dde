"""The shipped peers case runs every peer and baseline, at its defaults and at the setting
that should make it exact, on the families issue 17 names."""

from __future__ import annotations

from pathlib import Path

from benchharness.algorithms.peers import PEER_NAMES
from benchharness.case import load_case

ROOT = Path(__file__).resolve().parents[3]


def test_peers_case_covers_every_peer_and_family():
    case = load_case(ROOT / "cases" / "peers.toml")
    names = {g.name for g in case.algorithms}
    assert names >= {*PEER_NAMES, "linearized_bregman", "admm_bp", "gelma", "ista", "fista"}
    specs = {(s.family, s.params.get("complex"), s.params.get("normalize"))
             for s in case.instance_specs}
    assert {f for f, _, _ in specs} == {"gaussian", "certified", "array_imaging", "partial_dct"}
    assert ("certified", True, None) in specs and ("certified", False, None) in specs
    assert ("array_imaging", None, True) in specs and ("array_imaging", None, False) in specs
    # a swept method keeps its defaults among the points (an empty settings label)
    labels: dict[str, set[str]] = {}
    for grid in case.algorithms:
        labels.setdefault(grid.name, set()).add(grid.settings_label)
    for name in ("spgl1_bp", "spgl1_lasso", "sklearn_lasso", "skglm_lasso", "celer_lasso",
                 "pyproximal_fista", "linearized_bregman", "admm_bp"):
        assert "" in labels[name] and len(labels[name]) >= 2, name
