"""One-within-factor repeated-measures ANOVA over many replicates at once (power simulations).

`batch_rm_anova` computes, for an array of R complete studies, exactly what `rm_anova` gives for
each of them (F, Mauchly's test, ε_GG, Lecoutre's ε_HF, the GG/HF correction rule, η²), with
array operations over the replicates: the contrast scores of every replicate by one matrix
product, their covariances by one batched product and their eigenvalues by one batched
`eigvalsh`. A power analysis of 1,000 replicates of ~30 measures then costs one call per
measure instead of 30,000 table reshapes. The formulas and thresholds are those of
`analysis.anova` and `analysis.sphericity` (read their docstrings); the tests check every
replicate against `rm_anova` to 1e-10.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from analysis.anova import ANOVA_COLUMNS
from analysis.errors import AnalysisError, DataError
from analysis.sphericity import orthonormal_contrasts

__all__ = ["BatchAnova", "batch_rm_anova", "replicate_array"]


def replicate_array(y: object, *, what: str = "y") -> np.ndarray:
    """`y` as a float (R, n, k) array of R replicates × n participants × k conditions.

    Raises `DataError` unless it is numeric, three-dimensional, finite (complete cases only: a
    replicate with a missing value must be analysed with `rm_anova`, which drops listwise), with
    R ≥ 1, n ≥ 2 participants and k ≥ 2 conditions.
    """
    try:
        arr = np.asarray(y, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DataError(
            f"{what} must be a numeric array of shape (replicates, participants, conditions); "
            f"cannot convert it to numbers: {exc}"
        ) from None
    if arr.ndim != 3:
        raise DataError(
            f"{what} must have shape (replicates, participants, conditions); got shape {arr.shape}"
        )
    r, n, k = arr.shape
    if r < 1 or n < 2 or k < 2:
        raise DataError(
            f"{what} needs at least 1 replicate, 2 participants and 2 conditions; got shape "
            f"{arr.shape} (replicates, participants, conditions)"
        )
    bad = ~np.isfinite(arr)
    if bad.any():
        where = tuple(int(v) for v in np.argwhere(bad)[0])
        raise DataError(
            f"{what} holds {int(bad.sum())} non-finite value(s), the first at (replicate, "
            f"participant, condition) = {where}: {arr[where]!r}; the batch path takes complete "
            "cases only (use rm_anova, which drops incomplete participants listwise)"
        )
    return arr


def _check_options(alpha: float, hf_threshold: float) -> None:
    if not (isinstance(alpha, int | float) and 0.0 < float(alpha) < 1.0):
        raise AnalysisError(f"alpha must be a number in (0, 1); got {alpha!r}")
    if not (isinstance(hf_threshold, int | float) and 0.0 < float(hf_threshold) <= 1.0):
        raise AnalysisError(f"hf_threshold must be a number in (0, 1]; got {hf_threshold!r}")


@dataclass(frozen=True)
class BatchAnova:
    """`rm_anova` of R replicates: every field is an (R,) array, entry r that replicate's value.

    Fields are those of `ANOVA_COLUMNS` (without `source`); `correction` holds "none", "GG" or
    "HF". Where `defined[r]` is False the replicate has no error variance (rm_anova raises
    `DataError` for it, and the analysis pipeline skips such a measure): all its statistics are
    NaN and its correction is "none".
    """

    F: np.ndarray
    df1: np.ndarray
    df2: np.ndarray
    p: np.ndarray
    W: np.ndarray
    mauchly_chi2: np.ndarray
    mauchly_df: np.ndarray
    mauchly_p: np.ndarray
    eps_gg: np.ndarray
    eps_hf: np.ndarray
    correction: np.ndarray
    df1_corr: np.ndarray
    df2_corr: np.ndarray
    p_corr: np.ndarray
    np2: np.ndarray
    ng2: np.ndarray
    defined: np.ndarray
    """(R,) bool: the F ratio is defined (the replicate has error variance)."""
    n_subjects: int

    @property
    def n_replicates(self) -> int:
        return int(self.F.shape[0])

    def row(self, r: int) -> dict[str, object]:
        """Replicate `r` as one `rm_anova` row (keys `ANOVA_COLUMNS` without `source`)."""
        return {c: getattr(self, c)[r].item() for c in ANOVA_COLUMNS if c != "source"}

    def to_frame(self, source: str = "condition") -> pd.DataFrame:
        """One row per replicate: `replicate`, then `rm_anova`'s columns (`source` = the factor
        name), then `defined`."""
        columns: dict[str, object] = {"replicate": np.arange(self.n_replicates), "source": source}
        columns.update({c: getattr(self, c) for c in ANOVA_COLUMNS if c != "source"})
        columns["defined"] = self.defined
        return pd.DataFrame(columns)


def _sphericity(z: np.ndarray, n_cells: int) -> dict[str, np.ndarray]:
    """`analysis.sphericity.sphericity` of (R, n, p) contrast scores, p ≥ 2, per replicate."""
    _, n, p = z.shape
    n_e = n - 1
    zc = z - z.mean(axis=1, keepdims=True)
    cov = np.matmul(zc.transpose(0, 2, 1), zc) / n_e
    lam = np.linalg.eigvalsh(cov)  # (R, p), ascending
    with np.errstate(divide="ignore", invalid="ignore"):
        eps_gg = lam.sum(axis=1) ** 2 / (p * (lam**2).sum(axis=1))
        denominator = p * (n_e - p * eps_gg)
        hf_defined = denominator > 1e-10 * p * n_e
        eps_hf = np.where(hf_defined, ((n_e + 1) * p * eps_gg - 2) / denominator, np.nan)
    nan = np.full(z.shape[0], np.nan)
    if n_e < p:
        return {"W": nan, "chi2": nan, "df": nan, "p": nan, "eps_gg": eps_gg, "eps_hf": eps_hf}
    testable = lam[:, 0] > lam[:, -1] * 1e-12
    safe = np.where(testable[:, None], lam, 1.0)
    log_w = np.sum(np.log(safe), axis=1) - p * np.log(safe.mean(axis=1))
    rho = 1.0 - (2 * p**2 + p + 2) / (6.0 * p * n_e)
    chi2 = -n_e * rho * log_w
    df = p * (p + 1) / 2 - 1
    w2 = (
        (p + 2)
        * (p - 1)
        * (p - 2)
        * (2 * p**3 + 6 * p**2 + 3 * n_cells + 2)
        / (288.0 * (n_e * p * rho) ** 2)
    )
    pr1 = stats.chi2.sf(chi2, df)
    pr2 = stats.chi2.sf(chi2, df + 4)
    return {
        "W": np.where(testable, np.exp(log_w), np.nan),
        "chi2": np.where(testable, chi2, np.nan),
        "df": np.where(testable, df, np.nan),
        "p": np.where(testable, pr1 + w2 * (pr2 - pr1), np.nan),
        "eps_gg": eps_gg,
        "eps_hf": eps_hf,
    }


def batch_rm_anova(y: object, *, alpha: float = 0.05, hf_threshold: float = 0.75) -> BatchAnova:
    """`rm_anova` of one within factor for each of R replicates in array `y` (R, n, k).

    `y[r, i, j]` is participant i's value in condition j of replicate r (conditions in the
    order `rm_anova` sorts their labels). Options and every definition are `rm_anova`'s:
    correction "none" when Mauchly's p ≥ `alpha`, else "HF" when ε_GG > `hf_threshold` (and
    ε_HF is defined), else "GG"; Mauchly undefined (n ≤ k − 1 or a singular covariance) lets ε
    alone decide; two conditions give ε = 1, W = 1, NaN test statistics and "none"; ε_HF is
    reported uncapped and capped at 1 when applied. Replicates without error variance are
    flagged in `defined` instead of raising (see `BatchAnova`).
    """
    _check_options(alpha, hf_threshold)
    arr = replicate_array(y)
    r_count, n, k = arr.shape
    c = orthonormal_contrasts(k)
    p_eff = k - 1
    z = np.matmul(arr, c)  # (R, n, p) contrast scores
    zbar = z.mean(axis=1)
    zc = z - zbar[:, None, :]
    ss = n * np.einsum("rp,rp->r", zbar, zbar)
    sse = np.einsum("rnp,rnp->r", zc, zc)
    subject_scores = arr.sum(axis=2) / np.sqrt(k)
    sc = subject_scores - subject_scores.mean(axis=1, keepdims=True)
    ss_subject = np.einsum("rn,rn->r", sc, sc)
    df1, df2 = float(p_eff), float(p_eff * (n - 1))
    defined = sse > 1e-12 * np.maximum(1.0, ss)
    with np.errstate(divide="ignore", invalid="ignore"):
        f_value = (ss / df1) / (sse / df2)
        np2 = ss / (ss + sse)
        ng2 = ss / (ss + ss_subject + sse)

    ones = np.ones(r_count)
    if p_eff == 1:
        nan = np.full(r_count, np.nan)
        sph = {"W": ones, "chi2": nan, "df": nan, "p": nan, "eps_gg": ones, "eps_hf": ones}
        correction = np.full(r_count, "none", dtype="<U4")
    else:
        sph = _sphericity(z, n_cells=k)
        violated = np.isnan(sph["p"]) | (sph["p"] < alpha)
        use_hf = violated & (sph["eps_gg"] > hf_threshold) & ~np.isnan(sph["eps_hf"])
        correction = np.where(violated, np.where(use_hf, "HF", "GG"), "none").astype("<U4")
    eps = np.where(
        correction == "GG",
        sph["eps_gg"],
        np.where(correction == "HF", np.minimum(1.0, sph["eps_hf"]), 1.0),
    )
    df1c, df2c = df1 * eps, df2 * eps
    p_unc = stats.f.sf(f_value, df1, df2)
    p_corr = stats.f.sf(f_value, df1c, df2c)

    def masked(values: np.ndarray) -> np.ndarray:
        return np.where(defined, values, np.nan)

    return BatchAnova(
        F=masked(f_value),
        df1=masked(df1 * ones),
        df2=masked(df2 * ones),
        p=masked(p_unc),
        W=masked(sph["W"]),
        mauchly_chi2=masked(sph["chi2"]),
        mauchly_df=masked(sph["df"]),
        mauchly_p=masked(sph["p"]),
        eps_gg=masked(sph["eps_gg"]),
        eps_hf=masked(sph["eps_hf"]),
        correction=np.where(defined, correction, "none").astype("<U4"),
        df1_corr=masked(df1c),
        df2_corr=masked(df2c),
        p_corr=masked(p_corr),
        np2=masked(np2),
        ng2=masked(ng2),
        defined=defined,
        n_subjects=n,
    )
