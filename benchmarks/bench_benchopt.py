"""Side by side with benchopt: the same FISTA sweep, with and without certified truths (issue 26).

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/bench_benchopt.py`` (``--quick``: 300 x
1500, 4 alphas). One BLAS thread: benchopt's and benchharness's processes then do the same
arithmetic the same way (with threads on a shared machine, benchopt's FISTA ran 12 times
slower than its size predicts).
Needs the ``bench`` extra (``pip install -e '.[bench]'``: benchopt). Prints one table;
nothing is asserted.

One Gaussian instance (1000 x 5000, k = 40, seed 0, drawn by benchharness; noise-free
unless ``--beta``) and one FISTA sweep over 16 alphas (tau = alpha ||A^T y||_inf), 500
iterations each, timed three ways in one run, each a fresh process:

* ``benchharness``: ``python -m benchharness run`` of a case file written here, cold
  (a fresh truth cache): 17 certified truths (BP and LASSO at the 16 tau, each by
  the primary, a second solver and a certificate), the 16 FISTA runs with their
  per-iteration histories, the results table and the report. The truth's share is
  read from the run's own log of seconds (results' ``truth_seconds``).
* ``benchopt callback``: a benchopt benchmark written here (a Lasso objective, the
  same A and y from an ``.npz``, a numpy FISTA with benchopt's ``callback``
  strategy): one run of 500 iterations per tau, the objective recorded on
  benchopt's log-spaced schedule -- benchopt's closest analogue of a history. It
  computes no truth at all.
* ``benchopt run_once``: the same FISTA run once per tau, the objective evaluated at
  the end only: benchopt's floor.

Then, on the same problem and taus, :func:`bh.truth.lasso` cold with its default
second solver (the LARS path for real data) against the same call with
``second_solver="osqp"`` (the default before issue 26): the second solver's share of
the truth, the figure issue 26 item 3 asks to bring down to a third.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd

import benchharness as bh

CASE = """\
description = "benchopt side by side: FISTA, 16 alphas x 500 iterations"
seeds = 1
beta = {beta}
max_iter = {iters}
tol = 1e-300

[truth]
cache = "truth-cache"
time_limit = 600.0

[[instances]]
family = "gaussian"
m = {m}
n = {n}
k = {k}

[algorithms.fista]
alpha = {alphas}
"""

OBJECTIVE = '''\
import numpy as np
from benchopt import BaseObjective


class Objective(BaseObjective):
    name = "Lasso"
    min_benchopt_version = "1.10"
    parameters = {"tau": %(taus)s}

    def set_data(self, A, y):
        self.A, self.y = A, y

    def get_objective(self):
        return dict(A=self.A, y=self.y, tau=self.tau)

    def evaluate_result(self, x):
        r = self.A @ x - self.y
        return dict(value=0.5 * float(r @ r) + self.tau * float(np.abs(x).sum()))

    def get_one_result(self):
        return dict(x=np.zeros(self.A.shape[1]))
'''

DATASET = '''\
import numpy as np
from benchopt import BaseDataset


class Dataset(BaseDataset):
    name = "drawn"

    def get_data(self):
        data = np.load(%(path)r)
        return dict(A=data["A"], y=data["y"])
'''

SOLVER = '''\
import numpy as np
from benchopt import BaseSolver
from benchopt.stopping_criterion import SufficientProgressCriterion


class Solver(BaseSolver):
    name = "fista"
    sampling_strategy = %(strategy)r
    %(criterion)s

    def set_objective(self, A, y, tau):
        self.A, self.y, self.tau = A, y, tau

    def run(self, callback):
        A, y, tau = self.A, self.y, self.tau
        h = 1.0 / np.linalg.norm(A, 2) ** 2
        x = self.x = np.zeros(A.shape[1])
        z, t = x.copy(), 1.0
        for _ in range(%(iters)d):
            if callable(callback) and not callback():
                break
            g = z - h * (A.T @ (A @ z - y))
            x_new = np.sign(g) * np.maximum(np.abs(g) - h * tau, 0.0)
            t_new = 0.5 * (1.0 + np.sqrt(1.0 + 4.0 * t * t))
            z = x_new + ((t - 1.0) / t_new) * (x_new - x)
            x, t = x_new, t_new
            self.x = x

    def get_result(self):
        return dict(x=self.x)
'''


def _timed(cmd: list[str], cwd: Path) -> float:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd[:3])} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    return seconds


def _benchopt(root: Path, strategy: str, taus: np.ndarray, data: Path, iters: int) -> float:
    bench = root / f"benchopt-{strategy}"
    (bench / "datasets").mkdir(parents=True)
    (bench / "solvers").mkdir()
    # benchopt stops a callback run when the objective stalls; 500 iterations are the
    # sweep's budget here, so the solver alone decides when to stop
    criterion = ("stopping_criterion = SufficientProgressCriterion(eps=1e-300, patience=10**9, "
                 "strategy='callback')" if strategy == "callback" else "")
    (bench / "objective.py").write_text(OBJECTIVE % {"taus": [float(t) for t in taus]})
    (bench / "datasets" / "drawn.py").write_text(DATASET % {"path": str(data)})
    (bench / "solvers" / "fista.py").write_text(
        SOLVER % {"strategy": strategy, "criterion": criterion, "iters": iters})
    cmd = ["benchopt", "run", str(bench), "-s", "fista", "-d", "drawn", "-r", "1",
           "-n", str(10 * iters), "--no-timeout", "--no-plot", "--no-html", "--no-cache",
           "--output", "out"]
    return _timed(cmd, root)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="300 x 1500, 4 alphas")
    ap.add_argument("--beta", type=float, default=0.0,
                    help="noise level (default 0: BP of noisy data is dense, its truth slow)")
    args = ap.parse_args()
    m, n, k, n_alpha = (300, 1500, 12, 4) if args.quick else (1000, 5000, 40, 16)
    beta, iters = args.beta, 500
    alphas = np.geomspace(0.02, 0.5, n_alpha)

    problem = bh.instances.make("gaussian", seed=0, m=m, n=n, k=k, beta=beta)
    A, y = np.asarray(problem.A), problem.y
    taus = alphas * float(np.abs(A.T @ y).max())
    print(f"# {m} x {n}, k = {k}, beta = {beta}; FISTA at {n_alpha} alphas x {iters} "
          f"iterations; OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}, "
          f"load {os.getloadavg()[0]:.1f}")

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        case = root / "sweep.toml"
        case.write_text(CASE.format(beta=beta, iters=iters, m=m, n=n, k=k,
                                    alphas=[float(a) for a in alphas]))
        out = root / "run"
        wall_bh = _timed([sys.executable, "-m", "benchharness", "run", str(case), "--out",
                          str(out)], root)
        cells = pd.read_parquet(out / "results.parquet")
        data = root / "data.npz"
        # the instance the run drew (the case's seed 0): the same A and y for benchopt
        drawn = bh.instances.make("gaussian", seed=int(cells["seed"].iloc[0]), m=m, n=n,
                                  k=k, beta=beta)
        np.savez(data, A=np.asarray(drawn.A), y=drawn.y)
        wall_cb = _benchopt(root, "callback", taus, data, iters)
        wall_once = _benchopt(root, "run_once", taus, data, iters)

    # imports and first calls paid before any clock (sklearn's LARS, OSQP, CVXPY)
    small = bh.instances.make("gaussian", seed=1, m=20, n=60, k=3, beta=beta)
    for second in ("auto", "osqp"):
        bh.truth.lasso(small, [0.1], second_solver=second, cache=False)
    seconds: dict[str, list[float]] = {"auto": [], "osqp": []}
    for _ in range(2):  # alternated, the best of two: the machine is shared
        for second in ("osqp", "auto"):
            t0 = time.perf_counter()
            solved = bh.truth.lasso(problem, taus, second_solver=second, cache=False)
            seconds[second].append(time.perf_counter() - t0)
    t_lars, t_osqp = min(seconds["auto"]), min(seconds["osqp"])
    t0 = time.perf_counter()
    bp = bh.truth.basis_pursuit(problem, cache=False)
    t_bp = time.perf_counter() - t0
    statuses = sorted({t.status for t in solved} | {bp.status})

    rows = [
        (f"benchharness run, cold ({n_alpha + 1} certified truths)", wall_bh, ""),
        ("benchopt, callback strategy (no truth)", wall_cb, f"{wall_bh / wall_cb:.2f}x"),
        ("benchopt, run_once (no truth)", wall_once, f"{wall_bh / wall_once:.2f}x"),
        (f"bh.truth.lasso x {n_alpha}, second solver LARS", t_lars, ""),
        (f"bh.truth.lasso x {n_alpha}, second solver OSQP", t_osqp,
         f"LARS/OSQP {t_lars / t_osqp:.2f}"),
        ("bh.truth.basis_pursuit", t_bp, ""),
        ("truth share of the run (BP + LASSO with LARS)", t_bp + t_lars,
         f"{(t_bp + t_lars) / wall_bh:.2f} of the run"),
    ]
    print(f"{'what':<52} {'seconds':>8}  ratio (benchharness / row)")
    for what, seconds, ratio in rows:
        print(f"{what:<52} {seconds:8.1f}  {ratio}")
    print(f"# truth statuses: {', '.join(statuses)}")
    print(textwrap.dedent("""\
        # ratios are within this run; the machine's load moves the seconds, not much
        # the ratios"""))


if __name__ == "__main__":
    main()
