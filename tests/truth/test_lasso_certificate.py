"""truth.lasso_certificate: KKT, duality gap and uniqueness of a LASSO solution."""

from __future__ import annotations

import numpy as np
import pytest

import benchharness as bh
from benchharness.truth import lasso_certificate


def test_uniqueness_is_decided_only_for_a_passing_certificate(monkeypatch):
    """A failed candidate (here x = 0 far below tau_max) has a large near-tight set E;
    forming A_E for it cost 37 s and 6 GB at m = 10^5. Its uniqueness is never asked."""
    p = bh.instances.make("certified_lasso", seed=0, m=40, n=120, k=4, lam=0.05)
    tau = p.meta["lam"]

    def refuse(*_):
        raise AssertionError("uniqueness decided for a failed certificate")

    with monkeypatch.context() as mp:
        mp.setattr(lasso_certificate, "injective_on_phases", refuse)
        cert = lasso_certificate.check_lasso(p.A, p.y, np.zeros(p.n), tau, tol=1e-9)
    assert not cert.passed and not cert.unique and not cert.certified
    # the planted minimizer passes, and its uniqueness is decided (true)
    cert = lasso_certificate.check_lasso(p.A, p.y, p.x_true, tau, tol=1e-9)
    assert cert.passed and cert.unique and cert.certified
    with monkeypatch.context() as mp:
        mp.setattr(lasso_certificate, "injective_on_phases", refuse)
        with pytest.raises(AssertionError, match="uniqueness decided"):
            lasso_certificate.check_lasso(p.A, p.y, p.x_true, tau, tol=1e-9)
