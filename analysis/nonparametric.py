"""Non-parametric checks for ordinal measures: Friedman with Kendall's W, Wilcoxon post-hoc."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from analysis._validate import to_wide
from analysis.posthoc import adjust_p, padjust_method, pairs

__all__ = ["FRIEDMAN_COLUMNS", "WILCOXON_COLUMNS", "friedman", "wilcoxon_posthoc"]

FRIEDMAN_COLUMNS = ["source", "n", "k", "chi2", "df", "p", "kendall_w"]
WILCOXON_COLUMNS = ["A", "B", "n", "V", "p_unc", "p_adj", "rbc", "method"]


def friedman(data: pd.DataFrame, dv: str, within: str | list[str], subject: str) -> pd.DataFrame:
    """Friedman's rank test over the within levels (cells for two factors), one row.

    Columns: source, n (complete participants), k (levels), chi2 (tie-corrected, as R's
    `friedman.test`), df = k − 1, p, kendall_w = chi2 / (n (k − 1)) (Kendall's coefficient of
    concordance, from the tie-corrected statistic). Complete cases only (see `rm_anova`).
    """
    wide = to_wide(data, dv, within, subject)
    y = wide.values
    n, k = y.shape
    res = stats.friedmanchisquare(*y.T)
    chi2 = float(res.statistic)
    result = pd.DataFrame(
        [
            {
                "source": ":".join(wide.factors),
                "n": n,
                "k": k,
                "chi2": chi2,
                "df": float(k - 1),
                "p": float(res.pvalue),
                "kendall_w": chi2 / (n * (k - 1)),
            }
        ],
        columns=FRIEDMAN_COLUMNS,
    )
    result.attrs["dropped"] = list(wide.dropped)
    return result


def _signed_rank(d: np.ndarray) -> tuple[int, float, float, str, float]:
    """(n non-zero, V = R+, rank-biserial r, method, two-sided p) of paired differences `d`.

    Follows R's `wilcox.test(paired = TRUE)` defaults: zero differences are dropped; the exact
    null distribution is used when fewer than 50 non-zero differences remain and there are no
    ties and no zeros, else the normal approximation with tie correction and continuity
    correction. V (sum of ranks of positive differences) is R's statistic; scipy reports
    min(R+, R−) for a two-sided test, so V is computed here.
    """
    nonzero = d[d != 0]
    n = nonzero.size
    if n == 0:
        return 0, 0.0, np.nan, "none", 1.0
    ranks = stats.rankdata(np.abs(nonzero))
    r_plus = float(ranks[nonzero > 0].sum())
    r_minus = float(ranks[nonzero < 0].sum())
    ties = np.unique(ranks).size != n
    zeros = n != d.size
    method = "exact" if (n < 50 and not ties and not zeros) else "normal"
    res = stats.wilcoxon(
        nonzero,
        zero_method="wilcox",
        correction=(method == "normal"),
        method="exact" if method == "exact" else "approx",
    )
    return n, r_plus, (r_plus - r_minus) / (r_plus + r_minus), method, float(res.pvalue)


def wilcoxon_posthoc(
    data: pd.DataFrame,
    dv: str,
    within: str | list[str],
    subject: str,
    *,
    padjust: str = "bonf",
) -> pd.DataFrame:
    """Pairwise Wilcoxon signed-rank tests (A − B) for every pair of levels, Bonferroni adjusted.

    Columns: A, B, n (non-zero differences), V (R's statistic: sum of ranks of positive
    differences), p_unc, p_adj ("bonf", "holm" or "none"), rbc (matched-pairs rank-biserial
    correlation (R+ − R−)/(R+ + R−)), method ("exact" for n < 50 without ties or zeros, else
    "normal": normal approximation with continuity correction, as R's default). Complete cases
    only, levels ordered as in `posthoc`.
    """
    padjust_method(padjust)
    wide = to_wide(data, dv, within, subject)
    y = wide.values
    labels = wide.cell_labels
    rows = []
    for i, j in zip(*pairs(y.shape[1])):
        n, v, rbc, method, p = _signed_rank(y[:, i] - y[:, j])
        rows.append(
            {
                "A": labels[i],
                "B": labels[j],
                "n": n,
                "V": v,
                "p_unc": p,
                "rbc": rbc,
                "method": method,
            }
        )
    result = pd.DataFrame(rows, columns=WILCOXON_COLUMNS)
    result["p_adj"] = adjust_p(result["p_unc"].to_numpy(dtype=float), padjust)
    result.attrs["dropped"] = list(wide.dropped)
    result.attrs["padjust"] = padjust
    return result
