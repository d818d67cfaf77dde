"""Whether each method's own claim of convergence holds against its exact truth.

A method that stops by its own rule says it has converged (status ``converged``); the
exact truth says whether it has: ``solved`` (``err_own_inf < solved_threshold``). A
*false claim* is a cell that says converged and is not solved; the report lists them
("claims converged, error 1.0"), per family and method, since a silent failure is what
a user cannot see without a truth.
"""

from __future__ import annotations

import pandas as pd

from .tables import Table
from .vocabulary import CellStatus

__all__ = ["FALSE_CLAIM_MIN_ERROR", "false_claims", "claims_table"]

#: A false claim is listed by name when its error to the own truth is at least this:
#: far from the answer, not a tolerance question.
FALSE_CLAIM_MIN_ERROR = 1e-2

_NOT_RUN = (CellStatus.UNSUPPORTED, CellStatus.UNAVAILABLE)


def _settings(df: pd.DataFrame) -> pd.Series:
    labels = df["settings"].astype(str) if "settings" in df.columns else pd.Series(
        "", index=df.index)
    return labels.replace("", "defaults")


def false_claims(df: pd.DataFrame) -> pd.DataFrame:
    """The cells that claim convergence while ``err_own >= FALSE_CLAIM_MIN_ERROR``."""
    status = df["status"].astype(str)
    bad = (status == CellStatus.CONVERGED) & ~df["solved"].astype(bool) & (
        df["err_own"].astype(float) >= FALSE_CLAIM_MIN_ERROR)
    return df[bad]


def claims_table(df: pd.DataFrame) -> Table | None:
    """Per family, method and settings: how often it claims convergence, how often it
    reaches its own truth, and its false claims. None for an empty frame."""
    if not len(df):
        return None
    d = df.assign(settings_label=_settings(df), status_text=df["status"].astype(str))
    kinds = {"cells": "count", "not run": "count", "claims converged": "share",
             "reached own truth": "share", "false claims": "count", "worst false claim": "error"}
    rows, index = [], []
    for (family, algorithm, settings), g in d.groupby(
            ["family", "algorithm", "settings_label"], observed=True, sort=True):
        ran = g[~g["status_text"].isin(_NOT_RUN)]
        claims = ran["status_text"] == CellStatus.CONVERGED
        solved = ran["solved"].astype(bool)
        wrong = ran[claims & ~solved]
        rows.append([
            float(len(g)), float(len(g) - len(ran)),
            float(claims.mean()) if len(ran) else float("nan"),
            float(solved.mean()) if len(ran) else float("nan"),
            float(len(wrong)),
            float(wrong["err_own"].astype(float).max()) if len(wrong) else float("nan"),
        ])
        index.append((str(family), str(algorithm), str(settings)))
    data = pd.DataFrame(rows, columns=list(kinds), index=pd.MultiIndex.from_tuples(
        index, names=["family", "algorithm", "settings"]))
    flagged = false_claims(d)
    listed = [f"{r.algorithm} on {r.instance} ({r.settings_label}, α={r.alpha:g}): claims "
              f"converged, error {float(r.err_own):.2g}" for r in flagged.itertuples()]
    note = ("claims converged: share of the cells that ran whose method stopped by its own "
            "rule (status converged); reached own truth: share solved (err_own_inf below "
            "solved_threshold); false claims: cells that claim convergence and are not "
            "solved, worst false claim their largest err_own; not run: unsupported (a "
            "real-only peer on complex data) or unavailable (its package not installed).")
    if listed:
        note += (f" Far from their answer (err_own ≥ {FALSE_CLAIM_MIN_ERROR:g}) while "
                 f"claiming convergence: {'; '.join(listed)}.")
    return Table(name="claims", title="Claims of convergence against the exact truth",
                 data=data, kinds=kinds, note=note)
