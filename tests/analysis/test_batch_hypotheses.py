"""Batch verdicts against evaluate_hypothesis replicate by replicate; power and its CI."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from stats_tables import long_table
from statsmodels.stats.proportion import proportion_confint

from analysis.anova import rm_anova
from analysis.batch_hypotheses import (
    PowerEstimate,
    batch_analysis,
    batch_confirmed,
    batch_verdicts,
    power_estimate,
    power_table,
)
from analysis.descriptives import descriptives
from analysis.errors import AnalysisError, DataError
from analysis.hypotheses import Hypothesis, HypothesisError, evaluate_hypothesis, parse_hypotheses
from analysis.posthoc import posthoc

# Not in sorted order on purpose: rm_anova and posthoc sort the labels, the batch keeps the
# columns as given and looks conditions up by label.
CONDITIONS = ("R-X", "R-H", "H-H", "R-T", "T-T")
EFFECTS = np.array([3.0, 2.0, 1.4, 0.8, 0.0])

HYPOTHESES = parse_hypotheses(
    [
        {"id": "lowest", "measure": "tlx", "condition": "T-T", "claim": "lowest"},
        {"id": "highest", "measure": "tlx", "condition": "R-X", "claim": "highest"},
        {"id": "lower", "measure": "tlx", "condition": "R-T", "claim": "lower_than", "vs": ["R-X"]},
        {
            "id": "higher",
            "measure": "tlx",
            "condition": "R-H",
            "claim": "higher_than",
            "vs": ["R-T", "T-T"],
        },
        {
            "id": "different",
            "measure": "tlx",
            "condition": "H-H",
            "claim": "different",
            "vs": "R-X",
        },
        {"id": "diff-all", "measure": "tlx", "condition": "R-X", "claim": "different"},
        {
            "id": "lowest-dir",
            "measure": "tlx",
            "condition": "T-T",
            "claim": "lowest",
            "significant": False,
        },
        {
            "id": "higher-dir",
            "measure": "tlx",
            "condition": "R-H",
            "claim": "higher_than",
            "vs": ["H-H"],
            "significant": False,
        },
        {
            "id": "different-dir",
            "measure": "tlx",
            "condition": "R-H",
            "claim": "different",
            "vs": ["H-H"],
            "significant": False,
        },
    ]
)


def reference_inputs(y: np.ndarray, *, alpha: float = 0.05) -> dict[str, object]:
    """What the analysis pipeline hands evaluate_hypothesis for one replicate: descriptives'
    means, rm_anova's p_corr (None when the ANOVA is undefined, and then no post-hoc table)
    and posthoc's table."""
    data = long_table(y, CONDITIONS)
    d = descriptives(data, "value", "condition", "participant")
    means = {str(c): float(m) for c, m in zip(d["condition"], d["mean"])}
    try:
        a = rm_anova(data, "value", "condition", "participant", alpha=alpha)
        anova_p: float | None = float(a["p_corr"].iloc[0])
        post = posthoc(data, "value", "condition", "participant", padjust="bonf")
    except DataError:
        anova_p, post = None, pd.DataFrame({"A": [], "B": [], "p_adj": []})
    return {"means": means, "posthoc": post, "anova_p": anova_p, "alpha": alpha}


def reference_verdicts(h: Hypothesis, inputs: list[dict[str, object]]) -> np.ndarray:
    return np.array([evaluate_hypothesis(h, **kw).confirmed for kw in inputs])


def replicates(seed: int, r: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return EFFECTS + rng.normal(size=(r, n, 5)) + rng.normal(size=(r, n, 1))


def test_every_kind_of_hypothesis_matches_evaluate_hypothesis_in_every_replicate():
    y = replicates(41, 60, 12)
    y[5, :, :] = 3.0  # identical answers: the ANOVA is undefined, significance claims fail
    y[6, :, 2] = y[6, :, 1]  # R-H and H-H tied means: "different" fails, directions fail
    y[7] = np.round(y[7])  # ties
    measure = batch_analysis(y, CONDITIONS)
    assert not measure.anova.defined[5]
    inputs = [reference_inputs(y[r]) for r in range(y.shape[0])]
    for h in HYPOTHESES:
        got = batch_confirmed(h, measure)
        ref = reference_verdicts(h, inputs)
        np.testing.assert_array_equal(got, ref, err_msg=h.id)
        # the data decide: every hypothesis is confirmed in some replicates and not in others
        assert 0 < got.sum() < got.size, (h.id, got.sum())
    sig = [h for h in HYPOTHESES if h.significant]
    assert not any(batch_confirmed(h, measure)[5] for h in sig)
    assert not batch_confirmed(HYPOTHESES[-1], measure)[6]


def test_alpha_is_applied_to_the_anova_and_the_comparisons():
    y = replicates(42, 40, 12)
    measure = batch_analysis(y, CONDITIONS, alpha=0.2)
    h = HYPOTHESES[0]
    got = batch_confirmed(h, measure, alpha=0.2)
    ref = reference_verdicts(h, [reference_inputs(y[r], alpha=0.2) for r in range(y.shape[0])])
    np.testing.assert_array_equal(got, ref)
    assert got.sum() > batch_confirmed(h, measure, alpha=0.05).sum()


def test_verdicts_of_several_measures_come_out_one_row_per_hypothesis():
    a = batch_analysis(replicates(43, 25, 10), CONDITIONS)
    b = batch_analysis(-replicates(44, 25, 10), CONDITIONS)
    hs = (
        Hypothesis("tlx", "T-T", "lowest", id="H1"),
        Hypothesis("sus", "T-T", "highest", id="H2"),
    )
    table = batch_verdicts(hs, {"tlx": a, "sus": b})
    assert table.shape == (2, 25) and table.dtype == bool
    np.testing.assert_array_equal(table[0], batch_confirmed(hs[0], a))
    np.testing.assert_array_equal(table[1], batch_confirmed(hs[1], b))


def test_unknown_measures_and_conditions_are_rejected_with_the_known_ones():
    measure = batch_analysis(replicates(45, 3, 6), CONDITIONS)
    with pytest.raises(HypothesisError, match=r"unknown measure 'sus'; known: tlx"):
        batch_verdicts([Hypothesis("sus", "T-T", "lowest")], {"tlx": measure})
    with pytest.raises(HypothesisError, match=r"unknown condition 'T-X'.*known: R-X, R-H"):
        batch_confirmed(Hypothesis("tlx", "T-X", "lowest"), measure)
    with pytest.raises(HypothesisError, match=r"unknown condition 'Q'"):
        batch_confirmed(Hypothesis("tlx", "T-T", "lower_than", vs=("Q",)), measure)


def test_mismatched_inputs_are_rejected():
    y = replicates(46, 4, 6)
    with pytest.raises(AnalysisError, match=r"conditions must be 5 distinct labels"):
        batch_analysis(y, ["a", "b", "c", "d"])
    with pytest.raises(AnalysisError, match=r"conditions must be 5 distinct labels"):
        batch_analysis(y, ["a", "a", "c", "d", "e"])
    other = batch_analysis(replicates(47, 5, 6), CONDITIONS)
    with pytest.raises(AnalysisError, match=r"different numbers of replicates"):
        batch_verdicts(HYPOTHESES[:1], {"tlx": batch_analysis(y, CONDITIONS), "sus": other})
    with pytest.raises(AnalysisError, match=r"alpha must be a number in \(0, 1\)"):
        batch_confirmed(HYPOTHESES[0], other, alpha=0.0)


def wilson(k: int, n: int, z: float) -> tuple[float, float]:
    """The Wilson score interval in closed form (Wilson 1927)."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


@pytest.mark.parametrize(("k", "n"), [(0, 50), (13, 50), (160, 200), (200, 200), (1, 1)])
def test_power_is_the_share_confirmed_with_the_wilson_interval(k, n):
    confirmed = np.zeros(n, dtype=bool)
    confirmed[:k] = True
    est = power_estimate(np.random.default_rng(k).permutation(confirmed))
    assert isinstance(est, PowerEstimate) and est.power == k / n
    lo, hi = wilson(k, n, 1.959963984540054)
    np.testing.assert_allclose([est.ci_low, est.ci_high], [lo, hi], rtol=1e-9, atol=1e-12)
    ref = proportion_confint(k, n, alpha=0.05, method="wilson")
    np.testing.assert_allclose([est.ci_low, est.ci_high], ref, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(("k", "n"), [(0, 40), (7, 40), (40, 40)])
def test_power_with_the_exact_clopper_pearson_interval_matches_statsmodels(k, n):
    confirmed = np.arange(n) < k
    est = power_estimate(confirmed, method="exact", confidence=0.9)
    ref = proportion_confint(k, n, alpha=0.1, method="beta")
    np.testing.assert_allclose([est.ci_low, est.ci_high], np.nan_to_num(ref, nan=0.0), atol=1e-12)


@pytest.mark.parametrize(
    ("confirmed", "options", "message"),
    [
        (np.array([1, 0, 1]), {}, r"boolean array.*got dtype int64 and shape \(3,\)"),
        (np.zeros((2, 3), dtype=bool), {}, r"1-D boolean array.*shape \(2, 3\)"),
        (np.zeros(0, dtype=bool), {}, r"non-empty"),
        (np.ones(5, dtype=bool), {"confidence": 95}, r"confidence must be a number in \(0, 1\)"),
        (np.ones(5, dtype=bool), {"method": "wald"}, r"method must be 'wilson' or 'exact'"),
    ],
)
def test_bad_verdicts_and_options_are_rejected(confirmed, options, message):
    with pytest.raises(AnalysisError, match=message):
        power_estimate(confirmed, **options)


def test_the_power_table_has_one_row_per_hypothesis_with_its_estimate():
    verdicts = np.array([[True, False, True, True], [False, False, False, False]])
    hs = HYPOTHESES[:2]
    table = power_table(hs, verdicts)
    assert table.columns.tolist() == [
        "id",
        "measure",
        "condition",
        "claim",
        "replicates",
        "confirmed",
        "power",
        "ci_low",
        "ci_high",
    ]
    assert table["id"].tolist() == ["lowest", "highest"]
    assert table["confirmed"].tolist() == [3, 0] and table["replicates"].tolist() == [4, 4]
    assert tuple(table.iloc[0][["power", "ci_low", "ci_high"]]) == power_estimate(verdicts[0])
    with pytest.raises(AnalysisError, match=r"verdicts must have shape \(2, replicates\)"):
        power_table(hs, verdicts[:1])
