"""Replicate arrays as the long tables the analysis functions read (tests and benchmarks)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd


def long_table(y: np.ndarray, conditions: Sequence[str] | None = None) -> pd.DataFrame:
    """One replicate ``y`` (n participants, k conditions) as a long table: participant
    P00.., condition ``conditions`` (default C0, C1, ..: labels sort in column order), value."""
    n, k = y.shape
    labels = [f"C{j}" for j in range(k)] if conditions is None else list(conditions)
    if len(labels) != k:
        raise ValueError(f"{len(labels)} condition labels for {k} columns of y")
    return pd.DataFrame(
        {
            "participant": np.repeat([f"P{i:02d}" for i in range(n)], k),
            "condition": np.tile(labels, n),
            "value": y.ravel(),
        }
    )
