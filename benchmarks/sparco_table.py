"""The BP truth of each Sparco problem: status, ||x_bp||_1, seconds (the table of docs/sparco.md).

Run from the repository root::

    python benchmarks/sparco_table.py                        # all 14 problems, seed 0
    python benchmarks/sparco_table.py --problems 2 9 10 --time-limit 120
    python benchmarks/sparco_table.py --published path/to/sparco/solutions

Each problem is built at Sparco's default size (``bh.instances.make("sparco",
problem=N, seed=0)``) and solved by ``bh.truth.basis_pursuit`` without a cache, each
solver call limited to ``--time-limit`` seconds (a limit reached is the status
``timeout``, not a failure of the script). The seconds are the wall time of that call
on whatever else the machine runs: compare them within one run only; the CPU seconds
(this process, all its threads) depend less on the load. The route is how column
generation ended: on a working set of that many columns, or with the whole problem
after a working set of that size (``bp_whole.WHOLE_SHARE``).

``--published`` names the ``solutions/`` folder of a Sparco distribution: its
``solutionBPNNN.mat`` files hold SPGL1's BP root-finding history, and the script prints
the tau of the last step (SPGL1's estimate of ``||x_bp||_1``) and its residual norm
beside ours, read with scipy.io.loadmat.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np
import scipy.io

import benchharness as bh
from benchharness.errors import BasisPursuitWarning
from benchharness.instances.sparco import DEFINITIONS


def _published(folder: Path | None, number: int) -> tuple[float, float] | None:
    if folder is None:
        return None
    path = folder / f"solutionBP{number:03d}.mat"
    if not path.is_file():
        return None
    data = scipy.io.loadmat(path)
    return float(data["tauHist"].ravel()[-1]), float(data["rNormHist"].ravel()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, nargs="*", default=list(DEFINITIONS))
    parser.add_argument("--time-limit", type=float, default=300.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--published", type=Path, default=None)
    args = parser.parse_args()
    print("| problem | shape | status | ‖x_bp‖₁ | ‖x0‖₁ | seconds | CPU seconds | route | "
          "SPGL1 tau | SPGL1 residual |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for number in args.problems:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", BasisPursuitWarning)  # the square problems
            p = bh.instances.make("sparco", problem=number, seed=args.seed)
        start, cpu = time.perf_counter(), time.process_time()
        truth = bh.truth.basis_pursuit(p, time_limit=args.time_limit, cache=False)
        seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
        whole = truth.info.get("whole_problem_after")
        route = (f"whole after {whole}" if whole is not None
                 else f"columns: {truth.info.get('working_set')}")
        l1 = float(np.abs(truth.x).sum()) if truth.x is not None else float("nan")
        pub = _published(args.published, number)
        spgl1 = "—" if pub is None else f"{pub[0]:.10g} | {pub[1]:.2g}"
        if pub is None:
            spgl1 += " | —"
        print(f"| {number:03d} | {p.m} x {p.n} | {truth.status} | {l1:.10g} | "
              f"{float(np.abs(p.x_true).sum()):.10g} | {seconds:.1f} | {cpu:.1f} | {route} | "
              f"{spgl1} |", flush=True)


if __name__ == "__main__":
    main()
