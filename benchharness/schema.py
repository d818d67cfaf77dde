"""The results table: one row per cell (instance x beta x seed x algorithm x alpha).

This module is the single declaration of the row's columns and dtypes; the runner
writes rows with exactly these columns, ``load()`` checks them, ``docs/results.md``
documents each one, and a test keeps the three in step.
"""

from __future__ import annotations

from .vocabulary import BUDGETS, EPSILONS, NOT_COMPUTED, TRUTH_COLUMN_VALUES, CellStatus

__all__ = [
    "EPSILONS",
    "BUDGETS",
    "RESULT_COLUMNS",
    "HISTORY_TABLE_COLUMNS",
    "KEY_COLUMNS",
    "NOT_COMPUTED",
    "CATEGORY_DOMAINS",
    "eps_label",
    "iters_own_col",
    "products_own_col",
    "PRODUCT_COLUMNS",
    "LATER_COLUMNS",
    "BPDN_COLUMNS",
    "LATER_TEXT_COLUMNS",
    "iters_true_col",
    "iters_bpdn_col",
    "budget_col",
]

# EPSILONS and BUDGETS (the iters_* and err_true_at_* columns) are vocabulary's: the
# method layer records at them too, and must not import the results schema.


def eps_label(eps: float) -> str:
    """``1e-2 -> '1e-02'``: a fixed spelling, so column names are stable."""
    return f"{eps:.0e}"


def iters_own_col(eps: float) -> str:
    return f"iters_own_{eps_label(eps)}"


def products_own_col(eps: float) -> str:
    return f"products_own_{eps_label(eps)}"


def iters_true_col(eps: float) -> str:
    return f"iters_true_{eps_label(eps)}"


def iters_bpdn_col(eps: float) -> str:
    return f"iters_bpdn_{eps_label(eps)}"


def budget_col(budget: int) -> str:
    return f"err_true_at_{budget}"


# name -> pandas dtype. "category" columns are stored as strings and made categorical by load().
RESULT_COLUMNS: dict[str, str] = {
    # identity
    "run": "category",
    "case": "category",
    "cell_id": "string",
    "family": "category",
    "instance": "category",
    "params": "string",
    "m": "int64",
    "n": "int64",
    "is_complex": "bool",
    "seed": "int64",
    "beta": "float64",
    "sigma": "float64",  # BPDN bound in noise units; NaN on noise-free cells
    "algorithm": "category",
    "settings": "string",
    "alpha": "float64",
    "tau": "float64",
    "own_truth": "category",
    # references
    "has_x_true": "bool",
    "has_x_bp": "bool",
    "has_x_lasso": "bool",
    "has_x_bpdn": "bool",
    # final accuracy
    "err_x_true": "float64",
    "err_x_bp": "float64",
    "err_x_lasso": "float64",
    "err_x_bpdn": "float64",
    "err_own": "float64",
    "err_own_inf": "float64",
    "residual": "float64",
    "l1_norm": "float64",
    "bp_lower_bound": "float64",
    "bp_gap": "float64",
    "objective": "float64",
    "objective_own_truth": "float64",
    # support recovery against x_true
    "support_threshold": "float64",
    "true_support": "Int64",
    "found": "Int64",
    "missed": "Int64",
    "ghosts": "Int64",
    "exact_support": "boolean",
    # iterations to accuracy
    **{iters_own_col(e): "float64" for e in EPSILONS},
    **{products_own_col(e): "float64" for e in EPSILONS},
    **{iters_true_col(e): "float64" for e in EPSILONS},
    **{iters_bpdn_col(e): "float64" for e in EPSILONS},
    "min_err_x_bpdn": "float64",  # the history's closest approach to x_bpdn(sigma)
    "iter_min_err_x_bpdn": "float64",  # and its iteration
    **{budget_col(b): "float64" for b in BUDGETS},
    "solved": "bool",
    "solved_threshold": "float64",
    "claim_held": "boolean",
    # run facts
    "iterations": "int64",
    "products": "Int64",
    "max_iter": "int64",
    "status": "category",
    "bp_status": "category",  # a TruthStatus value, or NOT_COMPUTED
    "lasso_status": "category",
    "bpdn_status": "category",
    "truth_status": "category",
    "truth_error": "string",  # why the own truth is not certified; '' when it is
    "seconds_algorithm": "float64",
    "seconds_truth": "float64",
    "seconds_per_iter": "float64",
    "error": "string",
}

#: The columns of the product counter (``Trace.products``): absent from runs written
#: before it, which the loader fills with NA.
PRODUCT_COLUMNS: tuple[str, ...] = ("products", *(products_own_col(e) for e in EPSILONS))

#: Columns added after the first runs were written: the loader fills them with NA in
#: older runs (``claim_held``: the audit of a method's claim of convergence).
LATER_COLUMNS: tuple[str, ...] = (*PRODUCT_COLUMNS, "claim_held")

#: Text columns added later, and what the loader fills in runs written before them.
LATER_TEXT_COLUMNS: dict[str, str] = {"truth_error": ""}

#: The BPDN columns, absent from runs written before them, and what the loader fills
#: in there (those runs had no sigma: every cell a noise-free one; or, for the
#: iterations to x_bpdn and the closest approach, no history column to take them from).
BPDN_COLUMNS: dict[str, object] = {"sigma": float("nan"), "has_x_bpdn": False,
                                   "err_x_bpdn": float("nan"), "bpdn_status": NOT_COMPUTED,
                                   **{iters_bpdn_col(e): float("nan") for e in EPSILONS},
                                   "min_err_x_bpdn": float("nan"),
                                   "iter_min_err_x_bpdn": float("nan")}

#: The values a closed category column may hold (the other category columns hold names:
#: runs, cases, families, instances, algorithms). ``NOT_COMPUTED`` is the status of a
#: truth the cell did not need; status columns are never null.
CATEGORY_DOMAINS: dict[str, tuple[str, ...]] = {
    "own_truth": ("x_bp", "x_lasso", "x_bpdn"),
    "status": tuple(CellStatus),
    "bp_status": TRUTH_COLUMN_VALUES,
    "lasso_status": TRUTH_COLUMN_VALUES,
    "bpdn_status": TRUTH_COLUMN_VALUES,
    "truth_status": TRUTH_COLUMN_VALUES,
}

#: Columns that identify a cell independently of its id (for matching across runs);
#: ``sigma`` is NaN (a baseline file: empty) on a noise-free cell.
KEY_COLUMNS: tuple[str, ...] = ("case", "family", "instance", "seed", "beta", "algorithm",
                                 "settings", "alpha", "sigma")

#: history.parquet: one row per (cell, recorded iteration).
HISTORY_TABLE_COLUMNS: dict[str, str] = {
    "run": "category",
    "cell_id": "string",
    "iteration": "int64",
    "err_x_true": "float64",
    "err_x_bp": "float64",
    "err_x_lasso": "float64",
    "err_x_bpdn": "float64",  # to x_bpdn at the cell's sigma (its own column of a shared run)
    "err_own": "float64",
    "residual": "float64",
    "objective": "float64",
    "support_size": "int64",
}
