"""Atomic files and JSON-plain values: what run folders and the truth cache write with."""

from __future__ import annotations

import json
import math
import os
from pathlib import PurePosixPath

import numpy as np
import pandas as pd
import pytest

from benchharness.files import atomic_write, atomic_write_bytes, atomic_write_text, json_plain
from benchharness.store import RunFolder
from benchharness.vocabulary import CellStatus


def test_atomic_write_leaves_no_temp_files(tmp_path):
    atomic_write_text(tmp_path / "x.json", json.dumps({"a": 1}))
    assert os.listdir(tmp_path) == ["x.json"]
    assert json.loads((tmp_path / "x.json").read_text()) == {"a": 1}


def test_a_failed_write_keeps_the_old_file_and_leaves_nothing(tmp_path):
    target = tmp_path / "sub" / "t.bin"
    atomic_write_bytes(target, b"old")

    def half_then_fail(fh):
        fh.write(b"new but")
        raise RuntimeError("killed")

    with pytest.raises(RuntimeError, match="killed"):
        atomic_write(target, half_then_fail)
    assert target.read_bytes() == b"old"
    assert os.listdir(target.parent) == ["t.bin"]


def test_a_killed_writers_temporary_is_what_resume_removes(tmp_path, monkeypatch):
    # the temporary's name is the contract with RunFolder.remove_stale_temporaries
    run = RunFolder(tmp_path / "run")
    seen = []
    monkeypatch.setattr(os, "replace", lambda src, dst: seen.append(src))
    atomic_write_text(run.cells_dir / "c0.json", "{}")
    monkeypatch.undo()
    (left,) = seen
    assert os.path.exists(left)
    assert run.remove_stale_temporaries() == [run.cells_dir / os.path.basename(left)]
    assert not os.listdir(run.cells_dir)


def test_json_plain_values():
    value = {1: (np.int64(3), np.float32(0.5)), "a": np.arange(2), "b": np.bool_(True),
             "na": pd.NA, "s": CellStatus.FAILED, "nan": math.nan, "path": PurePosixPath("a/b")}
    plain = json_plain(value)
    assert plain == {"1": [3, 0.5], "a": [0, 1], "b": True, "na": None, "s": "failed",
                     "nan": plain["nan"], "path": "a/b"}
    assert math.isnan(plain["nan"])  # the cache keeps NaN
    assert json_plain(math.nan, nan_as_none=True) is None  # a row writes it as null
    assert type(plain["s"]) is str and type(plain["1"][0]) is int
    x = 0.1 + 0.2
    assert json.loads(json.dumps(json_plain(np.float64(x)))) == x  # every bit kept
