"""No test touches a user's truth cache: the session's cache is a temporary folder."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import benchharness as bh
from benchharness.runner import user_cache_dir


def test_the_session_cache_and_the_per_user_cache_are_temporary(_session_cache):
    root = Path(_session_cache)
    assert Path(os.environ[bh.truth.CACHE_ENV]).is_relative_to(root)
    if sys.platform.startswith("linux"):  # the per-user cache follows XDG_CACHE_HOME there
        assert user_cache_dir().is_relative_to(root)
        assert not user_cache_dir().is_relative_to(Path.home() / ".cache")
