"""The allocator setting is opt-in: a batch at large n leaves the process alone; the
function itself sets glibc's thresholds once (where there is glibc) and says so."""

from __future__ import annotations

import ctypes
import platform

import benchharness as bh
from benchharness.algorithms import allocator, ista


def test_a_large_batch_does_not_touch_the_allocator(monkeypatch):
    calls = []
    monkeypatch.setattr(ctypes, "CDLL", lambda *a, **k: calls.append(a))
    p = bh.instances.make("partial_dct", seed=0, m=2000, n=2**17, k=5)
    (t,) = ista(p, p.tau([0.5]), max_iter=3, tol=0)
    assert t.iterations == 3 and calls == []


def test_retain_freed_memory_sets_the_thresholds_once(monkeypatch):
    monkeypatch.setattr(allocator, "_done", False)
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    monkeypatch.delenv("MALLOC_MMAP_THRESHOLD_", raising=False)
    monkeypatch.delenv("MALLOC_TOP_PAD_", raising=False)
    seen = []

    class Libc:
        def mallopt(self, param, value):
            seen.append((param, value))
            return 1

    monkeypatch.setattr(ctypes, "CDLL", lambda *a, **k: Libc())
    glibc = platform.system() == "Linux" and platform.libc_ver()[0] == "glibc"
    assert allocator.retain_freed_memory() is glibc
    assert allocator.retain_freed_memory() is glibc
    if glibc:  # the mmap threshold first, once
        assert seen == [(-3, 32 * 2**20), (-1, 256 * 2**20)]
    monkeypatch.setattr(allocator, "_done", False)
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "1000")
    assert allocator.retain_freed_memory() is False  # the user's setting wins
