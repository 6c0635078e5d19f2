"""Paired post-hoc t-tests between every pair of within levels (or cells of two factors)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from scipy import stats
from statsmodels.stats.multitest import multipletests

from analysis._validate import WideTable, to_wide
from analysis.errors import AnalysisError

__all__ = ["POSTHOC_COLUMNS", "adjust_p", "posthoc"]

POSTHOC_COLUMNS = [
    "A",
    "B",
    "mean_A",
    "mean_B",
    "diff",
    "ci_low",
    "ci_high",
    "t",
    "df",
    "p_unc",
    "p_adj",
    "dz",
]

PADJUST_METHODS = {"bonf": "bonferroni", "bonferroni": "bonferroni", "holm": "holm", "none": None}


def padjust_method(padjust: str) -> str | None:
    """The statsmodels method of a `padjust` name (None for "none"); a clear error otherwise."""
    if padjust not in PADJUST_METHODS:
        raise AnalysisError(
            f"padjust must be one of {', '.join(map(repr, PADJUST_METHODS))}; got {padjust!r}"
        )
    return PADJUST_METHODS[padjust]


def adjust_p(p_values: np.ndarray, padjust: str) -> np.ndarray:
    """Adjust p-values as R's `p.adjust`: "bonf" (Bonferroni, capped at 1), "holm" or "none"."""
    method = padjust_method(padjust)
    p = np.asarray(p_values, dtype=float)
    if method is None or p.size == 0:
        return p.copy()
    return np.asarray(multipletests(p, method=method)[1], dtype=float)


def pairs(k: int) -> tuple[np.ndarray, np.ndarray]:
    """Column indices (i, j), i < j, of every pair of k cells in analysis order."""
    i, j = np.triu_indices(k, 1)
    return i, j


def paired_t(d: np.ndarray, axis: int) -> dict[str, Any]:
    """Paired t statistics of the differences ``d`` whose subjects run along ``axis``, one
    value per pair, by `posthoc`'s column names: diff = mean difference, its 95 % CI
    (ci_low, ci_high), t = diff / (SD / sqrt(n)), df = n - 1, two-sided p_unc, dz = diff / SD.
    A zero SD gives t = +-inf (p = 0) or NaN (diff 0). Shared by `posthoc` and
    `batch_posthoc`, so both give the same figures."""
    n = d.shape[axis]
    mean_d = d.mean(axis=axis)
    sd_d = d.std(axis=axis, ddof=1)
    se = sd_d / np.sqrt(n)
    df = float(n - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = mean_d / se
        dz = mean_d / sd_d
    p_unc = 2.0 * stats.t.sf(np.abs(t), df)
    q = stats.t.ppf(0.975, df)
    return {
        "diff": mean_d,
        "ci_low": mean_d - q * se,
        "ci_high": mean_d + q * se,
        "t": t,
        "df": df,
        "p_unc": p_unc,
        "dz": dz,
    }


def posthoc_from_wide(wide: WideTable, *, padjust: str = "bonf") -> pd.DataFrame:
    """`posthoc` on an already validated complete-case table (see `posthoc`)."""
    y = wide.values
    n = y.shape[0]
    i, j = pairs(y.shape[1])
    pt = paired_t(y[:, i] - y[:, j], axis=0)
    labels = np.asarray(wide.cell_labels, dtype=object)
    means = y.mean(axis=0)
    result = pd.DataFrame(
        {
            "A": labels[i],
            "B": labels[j],
            "mean_A": means[i],
            "mean_B": means[j],
            **pt,
            "p_adj": adjust_p(pt["p_unc"], padjust),
        },
        columns=POSTHOC_COLUMNS,
    )
    result.attrs["dropped"] = list(wide.dropped)
    result.attrs["n_subjects"] = n
    result.attrs["padjust"] = padjust
    return result


def posthoc(
    data: pd.DataFrame,
    dv: str,
    within: str | list[str],
    subject: str,
    *,
    padjust: str = "bonf",
) -> pd.DataFrame:
    """Paired t-tests for every pair of levels, one row per pair (A before B in level order).

    Columns: A, B, mean_A, mean_B, diff (= mean_A − mean_B), ci_low, ci_high (95% CI of the
    difference), t, df, p_unc, p_adj, dz (Cohen's d_z = mean difference / SD of differences).
    `padjust` is "bonf" (Bonferroni, capped at 1 as R's p.adjust), "holm" or "none". Levels
    follow a categorical dtype's category order, else their sorted order; with two within
    factors the pairs run over all cells, labelled "a:b". Complete cases only: incomplete
    participants are dropped listwise and listed in `result.attrs["dropped"]`.
    """
    padjust_method(padjust)
    return posthoc_from_wide(to_wide(data, dv, within, subject), padjust=padjust)
