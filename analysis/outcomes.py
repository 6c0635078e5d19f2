"""Tidy objective outcomes (task time, coverage, …) as measures next to the questionnaires:
the columns they must have and the check that turns a raw table into a clean copy."""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis.errors import DataError

__all__ = ["OUTCOME_COLUMNS", "validate_outcomes"]

OUTCOME_COLUMNS: tuple[str, ...] = ("participant", "condition", "measure", "value")


def validate_outcomes(outcomes: pd.DataFrame) -> pd.DataFrame:
    """Check tidy outcomes ``participant, condition, measure, value``; return a clean copy."""
    if not isinstance(outcomes, pd.DataFrame):
        raise DataError(f"outcomes must be a pandas DataFrame; got {type(outcomes).__name__}")
    missing = [c for c in OUTCOME_COLUMNS if c not in outcomes.columns]
    if missing:
        raise DataError(
            f"outcomes lack the columns {missing}; got {list(outcomes.columns)}; required: "
            f"{', '.join(OUTCOME_COLUMNS)}"
        )
    df = outcomes.loc[:, list(OUTCOME_COLUMNS)].copy()
    for col in ("participant", "condition", "measure"):
        blank = df[col].isna().to_numpy() | (df[col].astype(str).str.strip() == "").to_numpy()
        if blank.any():
            row = df.loc[blank].iloc[0]
            raise DataError(
                f"empty {col} in the outcomes row {row.to_dict()}; every row needs a "
                "participant, a condition and a measure"
            )
    values = pd.to_numeric(df["value"], errors="coerce")
    bad = values.isna().to_numpy() | ~np.isfinite(values.to_numpy(dtype=float))
    if bad.any():
        row = df.loc[bad].iloc[0]
        raise DataError(
            f"outcome value {row['value']!r} for participant {row['participant']!r}, condition "
            f"{row['condition']!r}, measure {row['measure']!r} is not a finite number"
        )
    df["value"] = values.astype(float)
    df["measure"] = df["measure"].astype(str)
    dup = df.duplicated(["participant", "condition", "measure"], keep=False)
    if dup.any():
        row = df.loc[dup].iloc[0]
        raise DataError(
            f"duplicated outcome for participant {row['participant']!r}, condition "
            f"{row['condition']!r}, measure {row['measure']!r}; accepted: one row per measure"
        )
    return df.reset_index(drop=True)
