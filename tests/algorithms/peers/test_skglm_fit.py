"""skglm's adapter through skglm's own fit, in the default test line.

The first numba-compiled skglm fit in a process costs about 10 s of compilation (which is
why tests/algorithms/peers/test_skglm.py is marked slow). Here a child process runs with
``NUMBA_DISABLE_JIT=1``: skglm's solver and the adapter run as the same Python source,
interpreted, in about 2 s on a 20 x 40 problem, and the answer is checked against a planted
unique LASSO minimizer.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("skglm")

ROOT = Path(__file__).resolve().parents[3]

CHILD = """
import json, warnings
import numpy as np
import benchharness as bh
warnings.simplefilter("ignore")
p = bh.instances.make("certified_lasso", seed=0, m=20, n=40, k=3, lam=0.05)
t = bh.solve(p, "skglm_lasso", tau=p.meta["lam"], ws_tol=1e-14)
print(json.dumps({"status": str(t.status), "iterations": int(t.iterations),
                  "products": int(t.products), "epochs": int(t.info["epochs"]), "n": p.n,
                  "rel": float(np.linalg.norm(t.x - p.x_true) / np.linalg.norm(p.x_true))}))
"""


def test_skglm_fit_reaches_the_planted_minimizer_and_counts_its_epochs(tmp_path):
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", CHILD], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["status"] == "converged" and out["rel"] < 1e-8
    # each epoch reads and writes a working set of at least 10 columns; one gradient over
    # all columns per outer iteration, and A^T y
    assert out["epochs"] > 0
    assert out["products"] >= -(-(2 * 10 * out["epochs"] + out["iterations"] * out["n"])
                                // out["n"]) + 1
