"""Paired post-hoc t-tests of every pair of conditions over many replicates at once.

`batch_posthoc` gives, for an array of R complete studies, what `analysis.posthoc` gives for
each (same pair order i < j, diff = mean_i − mean_j, the same p adjustment per replicate), as
array operations over the replicates. The tests check it against `posthoc` replicate by
replicate.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis.batch_anova import replicate_array
from analysis.errors import AnalysisError
from analysis.posthoc import POSTHOC_COLUMNS, padjust_method, paired_t, pairs

__all__ = ["BatchPosthoc", "batch_adjust_p", "batch_posthoc"]


def batch_adjust_p(p_values: object, padjust: str) -> np.ndarray:
    """`analysis.posthoc.adjust_p` along the last axis of `p_values` (one family per row).

    "bonf"/"bonferroni": m·p capped at 1; "holm": Holm's step-down (sorted ascending, m − i
    times the i-th, running maximum, capped at 1, as statsmodels and R's p.adjust); "none": a
    copy. NaN p-values count in m and stay NaN (sorted last, as statsmodels sorts them).
    """
    method = padjust_method(padjust)
    p = np.asarray(p_values, dtype=float)
    if method is None or p.size == 0:
        return p.copy()
    m = p.shape[-1]
    if method == "bonferroni":
        return np.minimum(p * m, 1.0)
    order = np.argsort(p, axis=-1)
    ranked = np.take_along_axis(p, order, axis=-1) * np.arange(m, 0, -1)
    stepped = np.minimum(np.maximum.accumulate(ranked, axis=-1), 1.0)
    out = np.empty_like(p)
    np.put_along_axis(out, order, stepped, axis=-1)
    return out


@dataclass(frozen=True)
class BatchPosthoc:
    """`posthoc` of R replicates. Pair arrays are (R, m) with m = k(k − 1)/2 pairs in the order
    of (`i`, `j`) — condition columns, i < j, as `posthoc` orders its rows; `means` is (R, k)."""

    i: np.ndarray
    """(m,) column of condition A of each pair."""
    j: np.ndarray
    """(m,) column of condition B of each pair."""
    means: np.ndarray
    diff: np.ndarray
    """mean_A − mean_B."""
    ci_low: np.ndarray
    ci_high: np.ndarray
    t: np.ndarray
    df: float
    p_unc: np.ndarray
    p_adj: np.ndarray
    dz: np.ndarray
    padjust: str

    @property
    def mean_a(self) -> np.ndarray:
        return self.means[:, self.i]

    @property
    def mean_b(self) -> np.ndarray:
        return self.means[:, self.j]

    def to_frame(self, conditions: Sequence[Hashable]) -> pd.DataFrame:
        """Long table: `replicate`, then `posthoc`'s columns, one row per replicate and pair
        (pairs in `posthoc`'s order); `conditions` names the k columns of the values."""
        labels = np.asarray(list(conditions), dtype=object)
        k = self.means.shape[1]
        if labels.shape != (k,):
            raise AnalysisError(
                f"conditions must name the {k} conditions; got {list(conditions)!r}"
            )
        r, m = self.diff.shape
        columns = {
            "replicate": np.repeat(np.arange(r), m),
            "A": np.tile(labels[self.i], r),
            "B": np.tile(labels[self.j], r),
            "mean_A": self.mean_a.ravel(),
            "mean_B": self.mean_b.ravel(),
            "df": self.df,
        }
        for c in ("diff", "ci_low", "ci_high", "t", "p_unc", "p_adj", "dz"):
            columns[c] = getattr(self, c).ravel()
        return pd.DataFrame(columns, columns=["replicate", *POSTHOC_COLUMNS])


def batch_posthoc(y: object, *, padjust: str = "bonf") -> BatchPosthoc:
    """Paired t-tests of every pair of the k conditions for each replicate of `y` (R, n, k).

    Pairs follow the columns of `y`: give them in the order `posthoc` sorts the labels
    (sorted, or a categorical's order) to get its rows and signs exactly.
    Per replicate and pair: diff = mean of y[:, i] − y[:, j], its 95% CI, t = diff / (SD/√n),
    df = n − 1, two-sided p_unc, p_adj adjusted over the replicate's m pairs (`padjust` "bonf",
    "holm" or "none"), dz = diff / SD. A zero SD of the differences gives t = ±inf (p = 0) or
    NaN (diff 0), exactly as `posthoc`.
    """
    padjust_method(padjust)
    arr = replicate_array(y)
    i, j = pairs(arr.shape[2])
    pt = paired_t(arr[:, :, i] - arr[:, :, j], axis=1)
    return BatchPosthoc(
        i=i,
        j=j,
        means=arr.mean(axis=1),
        **pt,
        p_adj=batch_adjust_p(pt["p_unc"], padjust),
        padjust=padjust,
    )
