"""One truth on the paper's rank-deficient imaging matrix in the default test line (the
tests of tests/truth/test_bp.py that share the session's imaging truth are slow ones).

Noise-free, the planted four-scatterer image is the BP solution: the truth must find it
through the row compression the matrix needs (63 of 100 singular values significant),
and the least-squares dual must not be what certifies it (it fails on this matrix).
"""

from __future__ import annotations

import warnings

import numpy as np

import benchharness as bh

from .conftest import TOL, rel


def test_the_imaging_bp_truth_is_the_planted_image_after_compression():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # RankDeficiencyWarning: the point of the instance
        p = bh.instances.make("array_imaging", seed=0)
    t = bh.truth.basis_pursuit(p, cache=False)
    assert t.status == "certified", t.message
    assert rel(t.x, p.x_true) <= TOL["planted"]
    assert t.info["compressed"] is True and t.info["compressed_rows"] == p.rank == 63 < p.m
    assert t.certificate["off_support_max"] < 1
    ls = bh.truth.check_bp(p.A, p.y, p.x_true)  # w = A_S (A_S^* A_S)^{-1} sign(x_S)
    assert ls.off_support_max > 1 and not ls.passed
    assert t.info["certificate_method"] != "least_squares"
    # feasibility and the objective, recomputed here
    assert np.linalg.norm(p.A @ t.x - p.y) <= TOL["kkt"] * np.linalg.norm(p.y)
    assert t.objective == np.abs(t.x).sum()
