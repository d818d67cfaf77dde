"""The report's numbers in tidy long form: one CSV row per number, at full precision."""

from __future__ import annotations

import pandas as pd

from .model import Report

__all__ = ["render_csv"]

_CSV_COLUMNS = ["run", "complete", "table", "family", "instance", "algorithm", "eps", "beta",
                "alpha", "statistic", "value"]


def render_csv(report: Report) -> str:
    parts = [t.long() for t in report.tables if len(t.data)]
    df = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()
    df = df.reindex(columns=_CSV_COLUMNS)
    df["run"] = report.run
    df["complete"] = not report.partial
    return df.to_csv(index=False)


