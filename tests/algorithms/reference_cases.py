"""The problems and settings of the stored iterates (``data/iterates_before_live_state.npz``,
written by the implementation before the batch owned the live-column state)."""

from __future__ import annotations

import functools
import warnings

import benchharness as bh
from benchharness.algorithms import fista, gelma, ista

CASES = ("gaussian", "certified_complex", "partial_dct")

METHODS = {
    "ista": (ista, {}),
    "fista": (fista, {}),
    "gelma": (gelma, {}),
    "gelma_whole_matrix": (functools.partial(gelma, step_rule="whole_matrix"), {}),
    "gelma_fixed": (gelma, {"dt": 0.5, "scale": 1.2}),
    "gelma_backoff": (gelma, {"margin": 3.0}),  # unstable by design: the back-off engages
}


def problem(case: str) -> bh.Problem:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if case == "gaussian":
            return bh.instances.make("gaussian", seed=3, m=40, n=120, k=5)
        if case == "certified_complex":
            return bh.instances.make("certified", seed=1, m=30, n=100, k=4, complex=True)
        return bh.instances.make("partial_dct", seed=2, m=64, n=256, k=5)
