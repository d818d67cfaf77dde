"""Fixtures of the runner tests: cases from TOML text, runs into ``tmp_path``, and one
truth cache a module."""

import pytest

from benchharness.case import parse_case
from benchharness.runner import RunOptions, run_case
from benchharness.store import RunFolder


@pytest.fixture(scope="session")
def make_case():
    """``make_case(text, name="small")``: the case of TOML ``text``, as if read from
    ``<name>.toml`` in this folder."""

    def make(text, name="small"):
        return parse_case(text, name=name, source=f"{name}.toml", base_dir=".")

    return make


@pytest.fixture
def run(tmp_path, make_case):
    """``run(text, name="run", options=None, **kw)``: the case of ``text`` run into
    ``tmp_path / name`` (``kw`` go to ``run_case``); its ``RunSummary``."""

    def run(text, name="run", options=None, **kw):
        return run_case(make_case(text), RunFolder(tmp_path / name), options or RunOptions(),
                        **kw)

    return run


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One truth cache for the module's runs (it is keyed by content: sharing is safe)."""
    path = tmp_path_factory.mktemp("truth-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("BENCHHARNESS_CACHE", str(path))
        yield path
