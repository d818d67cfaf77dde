"""Truth carries its status as the shared vocabulary's enum, whatever it was built from."""

import numpy as np
import pytest

import benchharness as bh
from benchharness.truth.result import TRUTH_STATUSES, Truth
from benchharness.vocabulary import TruthStatus


def test_status_strings_become_the_enum_and_unknown_words_are_refused():
    t = Truth(kind="bp", x=np.zeros(3), objective=0.0, status="certified")
    assert t.status is TruthStatus.CERTIFIED and t.status == "certified" and t.ok
    assert TRUTH_STATUSES[0] == "certified" and len(TRUTH_STATUSES) == 6
    with pytest.raises(ValueError):
        Truth(kind="bp", x=None, objective=np.inf, status="fine")


def test_a_cached_truth_comes_back_with_the_enum(tmp_path):
    p = bh.instances.make("gaussian", seed=0, m=20, n=60, k=3)
    first = bh.truth.basis_pursuit(p, cache=tmp_path)
    again = bh.truth.basis_pursuit(p, cache=tmp_path)
    assert first.status is again.status is TruthStatus.CERTIFIED
    assert np.array_equal(first.x, again.x)
