"""Fixtures of the command tests."""

import pytest

from benchharness.cli import main


@pytest.fixture
def cli(capsys):
    """``cli(*argv) -> (code, out, err)``: ``benchharness *argv`` in this process.

    Arguments may be paths; an option argparse rejects is its exit status, not a
    ``SystemExit``.
    """

    def run(*argv):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse rejects an option
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err

    return run
