"""What the case tests share: the repository's root, a case of two families and two
algorithms, and a parse of a TOML text named as a file would be."""

from pathlib import Path

from benchharness.case import parse_case

ROOT = Path(__file__).resolve().parents[2]

CASE = """
description = "two families, two algorithms"
seeds = 2
beta = [0.0, 0.05]
max_iter = 500

[[instances]]
family = "gaussian"
m = 20
sweep = { k = [2, 3], "n, normalize" = [[50, true], [60, false]] }

[[instances]]
family = "bernoulli"
m = 20
n = 40
seeds = [7]
beta = 0.1

[algorithms.gelma]
alpha = [2, 20]

[algorithms.fista]
alpha = 0.01
max_iter = 800

[compare]
err_factor = 5
gate_time = 2.0
"""


def parse_text(text, name="t"):
    return parse_case(text, name=name, source=f"{name}.toml", base_dir=".")
