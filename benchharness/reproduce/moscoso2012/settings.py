"""The paper's settings the reproduction reads the run at, and its verdict thresholds."""

from __future__ import annotations

__all__ = ["PAPER", "PRESETS", "FIG1_ALPHA", "FIG3_ALPHAS", "FISTA_ALPHA", "FIG4_ALPHAS",
           "FIG4_BETAS", "PAPER_BUDGET", "REFLECTIVITY_TOL", "MAJORITY", "FIGURES",
           "TABLE_FILE", "FRESH"]

PAPER = "Moscoso, Novikov, Papanicolaou, Ryzhik (section 3)"
PRESETS = ("fig1_three", "fig1_six", "fig1_four")
FIG1_ALPHA = 20.0
FIG3_ALPHAS = (2.0, 5.0, 10.0, 20.0)
FISTA_ALPHA = 0.01
FIG4_ALPHAS = (2.0, 20.0, 100.0, 200.0)
FIG4_BETAS = (0.05, 0.1, 0.3)
PAPER_BUDGET = 300
#: Fig. 2's "no apparent difference": max |x - x_true| at most this share of max x_true.
REFLECTIVITY_TOL = 1e-2
#: A Fig. 4 statement holds when it is true for at least this share of the noise seeds.
MAJORITY = 0.5
FIGURES = "figures"
TABLE_FILE = "moscoso2012.md"
#: What a stale run's message ends with.
FRESH = "make a fresh run: python -m benchharness run moscoso2012"
