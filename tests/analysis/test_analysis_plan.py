"""The analysis plan options where the report is made (alpha, hf_threshold, padjust), p values
near alpha, and what the method text says when Mauchly's test is undefined."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats
from statsmodels.stats.multitest import multipletests

from analysis.apa import posthoc_sentence, results_sentence
from analysis.errors import AnalysisError
from analysis.hypotheses import Hypothesis, evaluate_hypothesis, format_p
from analysis.pipeline import analyze
from analysis.report import write_report


def outcome(values: np.ndarray, measure: str = "time_s") -> pd.DataFrame:
    """A tidy outcome table from an (n, k) array; conditions C1..Ck."""
    n, k = values.shape
    return pd.DataFrame(
        [
            (f"P{i:02d}", f"C{j + 1}", measure, float(values[i, j]))
            for i in range(n)
            for j in range(k)
        ],
        columns=["participant", "condition", "measure", "value"],
    )


def box_epsilon(y: np.ndarray) -> float:
    """Greenhouse–Geisser ε from Box's formula on the double-centred covariance of the
    conditions (independent of the contrast algebra the package uses)."""
    s = np.cov(y, rowvar=False)
    k = s.shape[0]
    c = np.eye(k) - np.full((k, k), 1 / k)
    d = c @ s @ c
    return float(np.trace(d) ** 2 / ((k - 1) * np.trace(d @ d)))


def non_spherical(n: int = 30, seed: int = 7) -> np.ndarray:
    """Four conditions whose differences have very unequal variances, with an effect."""
    rng = np.random.default_rng(seed)
    base = rng.normal(0, 1, (n, 1))
    noise = rng.normal(0, 1, (n, 4)) * np.array([0.2, 0.3, 2.5, 0.25])
    return 10 + base + noise + np.array([0.0, 1.0, 2.5, 1.5])


@pytest.mark.parametrize(
    ("p", "alpha", "text"),
    [
        (0.0499, 0.05, "p = .0499"),
        (0.04996, 0.05, "p = .04996"),
        (0.0501, 0.05, "p = .050"),
        (0.05, 0.05, "p = .050"),
        (0.0499, None, "p = .050"),
        (0.00996, 0.01, "p = .00996"),
        (0.0004, 0.05, "p < .001"),
        (0.00005, 0.0001, "p < .0001"),
        (0.0002, 0.0001, "p = .0002"),
        (0.3, 0.05, "p = .300"),
    ],
)
def test_p_keeps_the_digits_that_put_it_on_its_side_of_alpha(p, alpha, text):
    assert format_p(p, alpha=alpha) == text


def test_printed_p_is_below_alpha_exactly_when_p_is():
    rng = np.random.default_rng(0)
    for alpha in (0.05, 0.01, 0.1):
        for p in alpha + rng.normal(0, 2e-4, 400):
            text = format_p(float(p), alpha=alpha)
            printed = float(text.split()[-1])
            assert (printed < alpha) == (p < alpha) or text.startswith("p < "), (p, text)
    with pytest.raises(AnalysisError, match=r"alpha must be a number in \(0, 1\); got 2"):
        format_p(0.1, alpha=2)


def test_sentences_and_verdicts_print_the_deciding_digits():
    row = {"F": 3.1, "df1_corr": 2.0, "df2_corr": 38.0, "p_corr": 0.0499, "np2": 0.14}
    row |= {"correction": "none", "eps_gg": 1.0, "eps_hf": 1.0}
    assert results_sentence("X", row, alpha=0.05) == (
        "X: a significant main effect of condition, F(2, 38) = 3.10, p = .0499, η²p = .14."
    )
    pairs = pd.DataFrame(
        {"A": ["a"], "B": ["b"], "mean_A": [1.0], "mean_B": [2.0], "p_adj": [0.0499]}
    )
    assert posthoc_sentence(pairs, alpha=0.05) == "Bonferroni post-hoc tests: a < b (p = .0499)."
    assert posthoc_sentence(pairs, alpha=0.05, padjust="holm").startswith("Holm post-hoc")
    v = evaluate_hypothesis(
        Hypothesis("m", "a", "lowest"),
        means={"a": 1.0, "b": 2.0},
        posthoc=pairs,
        anova_p=0.0499,
        alpha=0.05,
        padjust="holm",
    )
    assert v.confirmed
    assert v.tests == ("omnibus ANOVA: p = .0499", "a (M = 1.00) vs b (M = 2.00), Holm p = .0499")


def test_padjust_holm_adjusts_the_posthoc_tests_and_the_report_says_so(tmp_path: Path):
    y = non_spherical()
    res = analyze(None, outcomes=outcome(y), padjust="holm")
    i, j = np.triu_indices(4, 1)
    p_unc = [stats.ttest_rel(y[:, a], y[:, b]).pvalue for a, b in zip(i, j)]
    ref = multipletests(p_unc, method="holm")[1]
    np.testing.assert_allclose(res.posthoc["p_adj"].to_numpy(), ref, rtol=1e-10)
    md = write_report(res, tmp_path)["report_md"].read_text()
    assert "Pairwise paired t-tests with Holm adjustment." in md
    assert "Holm post-hoc tests:" in md and "Bonferroni" not in md
    plain = analyze(None, outcomes=outcome(y), padjust="none")
    np.testing.assert_allclose(plain.posthoc["p_adj"].to_numpy(), p_unc, rtol=1e-10)


def test_hf_threshold_decides_between_huynh_feldt_and_greenhouse_geisser():
    y = non_spherical()
    eps = box_epsilon(y)
    default = analyze(None, outcomes=outcome(y)).anova.iloc[0]
    assert default["mauchly_p"] < 0.05  # sphericity is violated
    assert default["eps_gg"] == pytest.approx(eps, rel=1e-9)
    assert default["correction"] == ("HF" if eps > 0.75 else "GG")
    low = analyze(None, outcomes=outcome(y), hf_threshold=eps - 0.01).anova.iloc[0]
    high = analyze(None, outcomes=outcome(y), hf_threshold=min(eps + 0.01, 1.0)).anova.iloc[0]
    assert (low["correction"], high["correction"]) == ("HF", "GG")
    for bad, what in ((0.0, "hf_threshold"), (1.5, "hf_threshold")):
        with pytest.raises(AnalysisError, match=f"{what} must be a number in"):
            analyze(None, outcomes=outcome(y), hf_threshold=bad)
    with pytest.raises(AnalysisError, match=r"padjust must be one of 'bonf'.*got 'fdr'"):
        analyze(None, outcomes=outcome(y), padjust="fdr")


def test_method_text_says_what_was_done_when_mauchly_is_undefined(tmp_path: Path):
    rng = np.random.default_rng(3)
    y = rng.normal(0, 1, (3, 5)) + np.arange(5)  # 3 participants, 5 conditions
    res = analyze(None, outcomes=outcome(y))
    row = res.anova.iloc[0]
    assert np.isnan(row["mauchly_p"]) and row["correction"] == "GG"
    eps = f"{box_epsilon(y):.2f}".removeprefix("0")
    md = write_report(res, tmp_path)["report_md"].read_text()
    method = next(line for line in md.splitlines() if line.startswith("Method:"))
    assert (
        "Mauchly's test is undefined for 1 measure (fewer participants with complete data than "
        "conditions, or a singular covariance of the differences), so sphericity could not be "
        "tested and was not assumed: the correction was chosen from ε_GG alone, Huynh–Feldt if "
        "ε_GG > .75, else Greenhouse–Geisser (also where ε_HF is undefined): "
        f"time_s (n = 3, 5 conditions: GG, ε = {eps})."
    ) in method
    fine = write_report(analyze(None, outcomes=outcome(non_spherical())), tmp_path / "ok")
    assert "Mauchly's test is undefined" not in fine["report_md"].read_text()
