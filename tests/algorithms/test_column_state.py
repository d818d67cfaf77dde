"""Per-column state narrowed by one function over its fields (benchharness.algorithms
.column_state), and GeLMA's support state narrowed by the batch with it: a field added
to the state keeps the right columns with no other line of code."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np
import pytest

from benchharness.algorithms import gelma, support_state, support_step
from benchharness.algorithms.column_state import ColumnState, narrow_columns
from benchharness.algorithms.support_state import SupportState


@dataclass(eq=False)
class _Example(ColumnState):
    per_column: np.ndarray
    rows_by_column: np.ndarray
    entries: list
    optional: np.ndarray | None
    count: int
    facts: tuple = field(default=())


def test_every_kind_of_field_keeps_the_masks_columns():
    keep = np.array([True, False, True, True])
    state = _Example(per_column=np.arange(4.0), rows_by_column=np.arange(12).reshape(3, 4),
                     entries=["a", "b", "c", "d"], optional=None, count=7, facts=(1, 2, 3, 4))
    narrow_columns(state, keep)
    assert state.per_column.tolist() == [0.0, 2.0, 3.0]
    assert state.rows_by_column.tolist() == [[0, 2, 3], [4, 6, 7], [8, 10, 11]]
    assert state.entries == ["a", "c", "d"]
    assert state.optional is None and state.count == 7
    assert state.facts == (1, 2, 3, 4)  # a tuple is not per column


def test_a_list_of_the_wrong_length_is_an_error():
    state = _Example(np.zeros(2), np.zeros((1, 2)), ["only one"], None, 0)
    with pytest.raises(ValueError, match="1 entries for 2 live columns"):
        narrow_columns(state, np.array([True, False]))


@dataclass(eq=False)
class _Tagged(SupportState):
    """The support state with a field of its own: the original column of each live
    column, set once at the start and never touched by the rule."""

    tag: np.ndarray = field(default_factory=lambda: np.empty(0))
    tag_list: list = field(default_factory=list)


def test_a_field_added_to_the_support_state_is_narrowed_by_the_batch(gaussian, monkeypatch):
    """GeLMA at four taus whose columns stop at different iterations: at every step the
    added fields still hold the columns that are live (the rule's own ``cols``)."""
    start = SupportState.start

    def tagged_start(*args, **kwargs):
        base = start(*args, **kwargs)
        values = {f.name: getattr(base, f.name) for f in fields(base)}
        k = base.cols.size
        return _Tagged(**values, tag=np.arange(k) * 10, tag_list=[f"c{j}" for j in range(k)])

    monkeypatch.setattr(support_state.SupportState, "start", staticmethod(tagged_start))
    seen = []
    prepare = support_step.SupportStep.prepare

    def checked(self, iteration, rel_residual, s, R):
        st = self.state
        seen.append((st.cols.size, np.array_equal(st.tag, st.cols * 10)
                     and st.tag_list == [f"c{j}" for j in st.cols]))
        return prepare(self, iteration, rel_residual, s, R)

    monkeypatch.setattr(support_step.SupportStep, "prepare", checked)
    p = gaussian.problem
    traces = gelma(p, p.tau([0.5, 2.0, 20.0, 200.0]), max_iter=3000, tol=1e-10)
    assert len({t.iterations for t in traces}) == 4  # the columns stop one by one
    assert {size for size, _ in seen} == {1, 2, 3, 4}
    assert all(ok for _, ok in seen)
