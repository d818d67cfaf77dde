"""The support rule's tuned numbers (benchharness.algorithms.step_settings): one frozen
object, every field documented where it is declared, and read by the rule."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

from benchharness.algorithms import gelma, step_settings, support_step
from benchharness.algorithms.step_settings import SETTINGS, SupportSettings


def test_settings_are_frozen_and_the_public_names_read_them():
    with pytest.raises(dataclasses.FrozenInstanceError):
        SETTINGS.margin = 0.5  # type: ignore[misc]
    assert (support_step.SUPPORT_MARGIN, support_step.SETTLE, support_step.WINDOW,
            support_step.BLOWUP, support_step.BACKOFF) == (
        SETTINGS.margin, SETTINGS.settle, SETTINGS.window, SETTINGS.blowup, SETTINGS.backoff)


def test_every_field_is_documented_where_it_is_declared():
    """Each field has a ``#:`` comment block right above it (or above the fields
    declared with it), so its meaning and measurement travel with its value."""
    lines = inspect.getsource(step_settings.SupportSettings).splitlines()
    for field in dataclasses.fields(SupportSettings):
        at = next(i for i, line in enumerate(lines)
                  if line.strip().startswith(f"{field.name}:"))
        above = at - 1
        while not lines[above].strip().startswith("#:"):  # fields declared together
            assert lines[above].strip() and '"""' not in lines[above], field.name
            above -= 1


def test_the_rule_reads_the_settings(gaussian, monkeypatch):
    """dt by alpha comes from the settings' knots: flat knots give their dt at every
    alpha, in the run's reported facts."""
    p = gaussian.problem
    monkeypatch.setattr(support_step, "SETTINGS",
                        dataclasses.replace(SETTINGS, dt_values=(0.25,) * 4))
    traces = gelma(p, p.tau(np.asarray([0.5, 200.0])), max_iter=5, tol=0)
    assert [t.info["dt"] for t in traces] == [0.25, 0.25]
    monkeypatch.setattr(support_step, "SETTINGS", SETTINGS)
    traces = gelma(p, p.tau(np.asarray([0.5, 200.0])), max_iter=5, tol=0)
    assert [t.info["dt"] for t in traces] == [0.5, pytest.approx(0.9)]
