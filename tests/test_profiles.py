"""Performance profiles: which solver definition applies, and ratios worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import benchharness as bh
from benchharness import profiles
from benchharness.errors import InvalidParameter
from benchharness.schema import EPSILONS, iters_own_col
from benchharness.store import RunFolder

INF = math.inf
NAN = math.nan
EPS = 1e-4
COL = iters_own_col(EPS)
OWN = {"gelma": "x_bp", "ista": "x_lasso", "fista": "x_lasso"}


def _frame(tmp_path, make_row, cells) -> pd.DataFrame:
    """A loaded run of ``cells``: ``(algorithm, alpha, seed, iterations to EPS)`` (other
    ε: never reached), or with a fifth entry, the instance."""
    run = RunFolder(tmp_path / "run")
    run.write_manifest({"status": "running"})
    for i, cell in enumerate(cells):
        algorithm, alpha, seed, iters, *instance = cell
        extra = {"instance": instance[0]} if instance else {}
        run.write_cell(make_row(
            cell_id=f"c{i:02d}", algorithm=algorithm, own_truth=OWN[algorithm],
            alpha=alpha, seed=seed, **{iters_own_col(e): NAN for e in EPSILONS} | {COL: iters},
            **extra,
        ))
    run.finalize()
    run.write_manifest({"status": "complete"})
    return bh.load(run.path)


# Disjoint α grids: GeLMA at 5 and 20, ISTA at 0.05 and 0.2. Problems (instance, seed, β=0):
# seed 0: all four ran; best is ista 0.2 at 50.   seed 1: all four ran; best ista 0.05 at 30.
# seed 2: only GeLMA ran (left out).              seed 3: all ran, none reached EPS.
DISJOINT = [
    ("gelma", 5.0, 0, 400.0), ("gelma", 20.0, 0, 100.0),
    ("ista", 0.05, 0, 200.0), ("ista", 0.2, 0, 50.0),
    ("gelma", 5.0, 1, NAN), ("gelma", 20.0, 1, 60.0),
    ("ista", 0.05, 1, 30.0), ("ista", 0.2, 1, NAN),
    ("gelma", 5.0, 2, 10.0), ("gelma", 20.0, 2, 10.0),
    ("gelma", 5.0, 3, NAN), ("gelma", 20.0, 3, NAN),
    ("ista", 0.05, 3, NAN), ("ista", 0.2, 3, NAN),
]
SOLVERS = ["gelma α=5", "gelma α=20", "ista α=0.05", "ista α=0.2"]  # α numeric, not "20" < "5"
# ratios t / min over the four: seed 0 over 50; seed 1 over 30; seed 3 all inf
DISJOINT_RATIOS = [[8.0, 2.0, 4.0, 1.0], [INF, 2.0, 1.0, INF], [INF, INF, INF, INF]]


@pytest.fixture
def disjoint(tmp_path, make_row):
    return _frame(tmp_path, make_row, DISJOINT)


def test_disjoint_alpha_grids_give_algorithm_alpha_solvers(disjoint):
    assert profiles.profile_definition(disjoint) == "algorithm_alpha"
    r = profiles.performance_ratios(disjoint, EPS)
    assert list(r.columns) == SOLVERS
    assert list(r.index.names) == ["family", "instance", "seed", "beta"]
    assert [k[2] for k in r.index] == [0, 1, 3]  # seed 2 was run by GeLMA only
    assert r.to_numpy().tolist() == DISJOINT_RATIOS


def test_disjoint_profile_summary_by_hand(disjoint):
    p = profiles.performance_profiles(disjoint)
    assert p.by == "algorithm_alpha" and not p.skipped
    assert p.solvers == tuple(SOLVERS)
    assert (p.problems, p.unshared, p.left_out) == (3, 1, ())
    assert p.unshared_instances == ("gaussian[m=20,n=50]",)
    assert set(p.ratios) == set(profiles.PROFILE_EPSILONS)
    assert p.ratios[EPS].to_numpy().tolist() == DISJOINT_RATIOS
    # the other ε: nobody ever reached them, every ratio inf on the same three problems
    assert np.isinf(p.ratios[1e-2].to_numpy()).all() and len(p.ratios[1e-2]) == 3
    t = p.table()
    assert list(t.data.index.names) == ["eps", "algorithm", "alpha"]
    at = t.data.xs(EPS, level="eps")
    expected = pd.DataFrame(  # rho(1), rho(2), rho(inf) over the ratios above
        [[0, 0, 1 / 3], [0, 2 / 3, 2 / 3], [1 / 3, 1 / 3, 2 / 3], [1 / 3, 1 / 3, 1 / 3]],
        columns=["best", "within 2x", "reached"],
        index=pd.MultiIndex.from_tuples([("gelma", 5.0), ("gelma", 20.0), ("ista", 0.05),
                                         ("ista", 0.2)], names=["algorithm", "alpha"]),
        dtype=float,
    )
    pd.testing.assert_frame_equal(at, expected)
    text = p.description()
    assert "a solver is an (algorithm, α) pair" in text
    assert "(family, instance, seed, β)" in text and "3 problems" in text
    assert "no α was run by every algorithm (gelma: 5, 20; ista: 0.05, 0.2)" in text
    assert "1 problem that not every solver ran is left out" in text


def _legacy_ratios(df: pd.DataFrame, eps: float) -> pd.DataFrame:
    """performance_ratios before (algorithm, α) solvers existed, verbatim."""
    col = iters_own_col(eps)
    keys = [*profiles.PROBLEM_KEYS, "algorithm"]
    grouped = df.assign(algorithm=df["algorithm"].astype(str)).groupby(
        keys, observed=True, sort=True
    )
    ran = grouped.size().unstack("algorithm")
    t = grouped[col].min().unstack("algorithm").astype(float)
    t = t[ran.notna().all(axis=1)]
    t = t.reindex(columns=sorted(t.columns)).sort_index().fillna(math.inf)
    best = t.min(axis=1)
    ratios = t.div(best.where(np.isfinite(best)), axis=0)
    return ratios.fillna(math.inf)


# Overlapping grids: both ran α = 2 (seeds 0, 1); GeLMA also 20, FISTA also 0.1.
OVERLAP = [
    ("gelma", 2.0, 0, 100.0), ("fista", 2.0, 0, 300.0),
    ("gelma", 2.0, 1, NAN), ("fista", 2.0, 1, 40.0),
    ("gelma", 20.0, 0, 10.0), ("fista", 0.1, 0, 5.0),
]


def test_overlapping_alpha_grids_keep_algorithm_solvers(tmp_path, make_row):
    df = _frame(tmp_path, make_row, OVERLAP)
    assert profiles.profile_definition(df) == "algorithm"
    r = profiles.performance_ratios(df, EPS)
    assert list(r.columns) == ["fista", "gelma"]
    assert list(r.index.names) == list(profiles.PROBLEM_KEYS)
    assert r.to_numpy().tolist() == [[3.0, 1.0], [1.0, INF]]  # only α = 2
    pd.testing.assert_frame_equal(r, _legacy_ratios(df, EPS))
    p = profiles.performance_profiles(df)
    assert (p.by, p.problems, p.unshared, p.shared_alphas) == ("algorithm", 2, 2, (2.0,))
    text = p.description()
    assert "a solver is an algorithm" in text and "2 problems, at α = 2." in text
    assert "2 problems that not every solver ran are left out" in text
    assert list(p.table().data.index.names) == ["eps", "algorithm"]
    # the per-(algorithm, α) profile on request: four solvers, problems (seed, β)
    forced = profiles.performance_ratios(df, EPS, by="algorithm_alpha")
    assert list(forced.columns) == ["fista α=0.1", "fista α=2", "gelma α=2", "gelma α=20"]
    assert forced.to_numpy().tolist() == [[1.0, 60.0, 20.0, 2.0]]  # only seed 0: all four
    with pytest.raises(InvalidParameter, match="unknown profile solver"):
        profiles.performance_ratios(df, EPS, by="alpha")


def test_the_cap_keeps_three_alphas_per_algorithm_and_ratios_among_them(tmp_path, make_row):
    alphas = [2.0, 5.0, 10.0, 20.0, 100.0, 200.0]
    # GeLMA alpha 5 would be best (10 iterations) but the cap leaves it out
    iters = {2.0: 400.0, 5.0: 10.0, 10.0: 200.0, 20.0: 10.0, 100.0: 10.0, 200.0: 80.0}
    cells = [("gelma", a, 0, iters[a]) for a in alphas]
    cells += [("fista", 0.01, 0, 160.0), ("fista", 0.1, 0, 40.0)]
    df = _frame(tmp_path, make_row, cells)
    p = profiles.performance_profiles(df)
    assert p.solvers == ("fista α=0.01", "fista α=0.1", "gelma α=2", "gelma α=10",
                         "gelma α=200")
    assert p.left_out == ("gelma α=5", "gelma α=20", "gelma α=100")
    assert p.ratios[EPS].to_numpy().tolist() == [[4.0, 1.0, 10.0, 5.0, 2.0]]  # best: 40
    assert "At most 3 α per algorithm" in p.description()
    assert "left out gelma α = 5, 20, 100." in p.description()
    assert profiles.MAX_PROFILE_ALPHAS == 3


def test_one_algorithm_is_skipped_with_its_reason(tmp_path, make_row):
    df = _frame(tmp_path, make_row, [("gelma", 2.0, 0, 10.0), ("gelma", 20.0, 0, 5.0)])
    p = profiles.performance_profiles(df)
    assert p.skipped and p.ratios == {} and p.table() is None
    assert p.description() == ("No performance profile: only one algorithm ran (gelma), "
                               "and a profile compares algorithms (the iteration tables "
                               "compare its α).")


def test_no_problem_shared_by_every_pair_is_skipped_with_its_reason(tmp_path, make_row):
    df = _frame(tmp_path, make_row, [("gelma", 2.0, 0, 10.0, "gaussian[a]"),
                                     ("ista", 0.1, 0, 5.0, "gaussian[b]")])
    p = profiles.performance_profiles(df)
    assert p.by == "algorithm_alpha" and p.table() is None
    assert p.description() == (
        "No performance profile: no (family, instance, seed, β) was run by every "
        "(algorithm, α) pair profiled (gelma: α = 2; ista: α = 0.1)."
    )
    assert profiles.performance_ratios(df, EPS).empty
