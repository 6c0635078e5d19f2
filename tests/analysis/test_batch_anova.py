"""batch_rm_anova against analysis.rm_anova, replicate by replicate, to 1e-10."""

from __future__ import annotations

import warnings
from collections import Counter

import numpy as np
import pandas as pd
import pytest
from scipy import stats
from stats_tables import long_table

from analysis.anova import ANOVA_COLUMNS, rm_anova
from analysis.batch_anova import batch_rm_anova
from analysis.errors import AnalysisError, DataError

RTOL = 1e-10
FIELDS = [c for c in ANOVA_COLUMNS if c not in ("source", "correction")]


def assert_matches_rm_anova(y: np.ndarray, **options: float) -> Counter[str]:
    """Every replicate of y equals rm_anova's row; returns the count of each correction."""
    batch = batch_rm_anova(y, **options)
    assert batch.n_replicates == y.shape[0] and batch.n_subjects == y.shape[1]
    for r in range(y.shape[0]):
        ref = rm_anova(long_table(y[r]), "value", "condition", "participant", **options)
        row = ref.iloc[0]
        got = batch.row(r)
        assert got["correction"] == row["correction"], f"replicate {r}"
        desired = row[FIELDS].to_numpy(dtype=float)
        actual = np.array([got[c] for c in FIELDS], dtype=float)
        np.testing.assert_allclose(
            actual, desired, rtol=RTOL, atol=0, equal_nan=True, err_msg=f"replicate {r}"
        )
    assert batch.defined.all()
    return Counter(batch.correction.tolist())


def heterogeneous(
    rng: np.random.Generator, r: int, n: int, k: int, spread: float = 2.5
) -> np.ndarray:
    """Replicates whose condition variances range from equal to unequal (log-SD up to
    `spread`): sphericity holds in some, is violated mildly in others and badly in the rest."""
    log_sd = np.linspace(0.0, spread, r)[:, None, None]
    scales = np.exp(log_sd * rng.normal(size=(r, 1, k)))
    return (
        rng.normal(size=(r, n, k)) * scales
        + rng.normal(size=(r, n, 1))
        + 0.3 * np.arange(k)[None, None, :]
    )


def test_every_replicate_matches_rm_anova_with_none_gg_and_hf_corrections():
    # n = 40 so that Mauchly detects mild violations (ε_GG > 0.75: the HF branch)
    y = heterogeneous(np.random.default_rng(11), 150, 40, 5, spread=0.6)
    counts = assert_matches_rm_anova(y)
    assert counts["none"] >= 10 and counts["GG"] >= 10 and counts["HF"] >= 10, counts


def test_options_alpha_and_hf_threshold_are_applied_as_rm_anova_applies_them():
    y = heterogeneous(np.random.default_rng(12), 80, 12, 4)
    counts = assert_matches_rm_anova(y, alpha=0.2, hf_threshold=0.6)
    assert counts["HF"] >= 5 and counts["GG"] >= 5, counts


def test_an_hf_epsilon_above_one_is_reported_uncapped_and_applied_capped_at_one():
    # spherical data and alpha 0.99: Mauchly "rejects" nearly always, ε_GG is high, ε_HF > 1
    y = heterogeneous(np.random.default_rng(21), 40, 12, 4, spread=0.0)
    counts = assert_matches_rm_anova(y, alpha=0.99)
    batch = batch_rm_anova(y, alpha=0.99)
    capped = (batch.correction == "HF") & (batch.eps_hf > 1)
    assert capped.sum() >= 5, counts
    np.testing.assert_array_equal(batch.df1_corr[capped], batch.df1[capped])
    np.testing.assert_array_equal(batch.p_corr[capped], batch.p[capped])


@pytest.mark.parametrize("n", [2, 3, 4])
@pytest.mark.parametrize("hf_threshold", [0.75, 0.2])
def test_fewer_participants_than_conditions_leave_mauchly_undefined_as_rm_anova_does(
    n, hf_threshold
):
    y = heterogeneous(np.random.default_rng(13 + n), 60, n, 5)
    counts = assert_matches_rm_anova(y, hf_threshold=hf_threshold)
    batch = batch_rm_anova(y, hf_threshold=hf_threshold)
    assert np.isnan(batch.mauchly_p).all() and np.isnan(batch.W).all()
    assert counts["none"] == 0  # an undefined test: ε alone decides
    if n == 2:
        # one degree of freedom: ε_GG = 1/p exactly and ε_HF undefined, so even where ε_GG
        # exceeds the threshold (0.25 > 0.2) the conservative GG is applied
        assert np.isnan(batch.eps_hf).all() and counts == Counter({"GG": 60})
    elif hf_threshold == 0.2:
        assert np.isfinite(batch.eps_hf).all() and counts == Counter({"HF": 60})


def test_two_conditions_give_unit_epsilon_and_no_test_as_rm_anova():
    y = heterogeneous(np.random.default_rng(17), 40, 9, 2)
    counts = assert_matches_rm_anova(y)
    batch = batch_rm_anova(y)
    assert counts == Counter({"none": 40})
    assert (batch.W == 1).all() and (batch.eps_gg == 1).all() and np.isnan(batch.mauchly_p).all()


def test_likert_ties_a_constant_column_and_a_singular_covariance_match_rm_anova():
    rng = np.random.default_rng(18)
    y = rng.integers(1, 8, size=(120, 10, 5)).astype(float)  # 7-point answers: many ties
    y[:40, :, 2] = 4.0  # one condition answered identically by everybody
    y[40:80, :, 4] = y[40:80, :, 3] + 1.0  # two conditions differ by a constant: singular
    assert_matches_rm_anova(y)
    assert np.isnan(batch_rm_anova(y).mauchly_p[40:80]).all()


def test_replicates_without_error_variance_are_flagged_where_rm_anova_raises():
    rng = np.random.default_rng(19)
    y = heterogeneous(rng, 6, 8, 4)
    # participant offset + condition offset, no interaction: no error variance at all
    y[2] = rng.normal(size=(8, 1)) + np.array([0.0, 1.0, 3.0, 2.0])
    y[4] = 5.0  # everybody answers 5 everywhere
    batch = batch_rm_anova(y)
    assert batch.defined.tolist() == [True, True, False, True, False, True]
    for r in (2, 4):
        with pytest.raises(DataError, match="no error variance"):
            rm_anova(long_table(y[r]), "value", "condition", "participant")
        row = batch.row(r)
        assert row["correction"] == "none"
        assert all(np.isnan(row[c]) for c in FIELDS), row
    keep = [0, 1, 3, 5]
    assert_matches_rm_anova(y[keep])
    np.testing.assert_array_equal(batch_rm_anova(y[keep]).F, batch.F[keep])


def test_a_replicate_gives_the_same_result_alone_and_in_a_batch():
    y = heterogeneous(np.random.default_rng(20), 30, 15, 5)
    whole = batch_rm_anova(y)
    alone = batch_rm_anova(y[7:8])
    for c in FIELDS:
        np.testing.assert_allclose(alone.row(0)[c], whole.row(7)[c], rtol=1e-13, equal_nan=True)


@pytest.mark.parametrize(
    ("y", "message"),
    [
        (np.zeros((20, 5)), r"shape \(replicates, participants, conditions\); got shape \(20, 5\)"),
        (np.zeros((0, 20, 5)), r"at least 1 replicate, 2 participants and 2 conditions"),
        (np.zeros((3, 1, 5)), r"at least 1 replicate, 2 participants.*got shape \(3, 1, 5\)"),
        (np.zeros((3, 20, 1)), r"2 conditions; got shape \(3, 20, 1\)"),
        (np.array([[["a", "b"], ["c", "d"]]]), r"cannot convert it to numbers"),
    ],
)
def test_bad_shapes_and_non_numbers_are_rejected_with_the_shape(y, message):
    with pytest.raises(DataError, match=message):
        batch_rm_anova(y)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_values_are_rejected_with_their_position(bad):
    y = np.ones((4, 6, 3))
    y[2, 5, 1] = bad
    with pytest.raises(DataError, match=r"the first at .* = \(2, 5, 1\).*complete cases only"):
        batch_rm_anova(y)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"alpha": 1.5}, r"alpha must be a number in \(0, 1\); got 1.5"),
        ({"alpha": "0.05"}, r"alpha must be a number"),
        ({"hf_threshold": 0.0}, r"hf_threshold must be a number in \(0, 1\]; got 0.0"),
    ],
)
def test_bad_options_are_rejected_as_rm_anova_rejects_them(options, message):
    with pytest.raises(AnalysisError, match=message):
        batch_rm_anova(np.ones((2, 5, 3)), **options)


def test_the_table_of_a_batch_stacks_the_rm_anova_tables_of_its_replicates():
    y = heterogeneous(np.random.default_rng(22), 5, 10, 4)
    table = batch_rm_anova(y).to_frame()
    assert table.columns.tolist() == ["replicate", *ANOVA_COLUMNS, "defined"]
    reference = pd.concat(
        [rm_anova(long_table(y[r]), "value", "condition", "participant") for r in range(5)],
        ignore_index=True,
    )
    pd.testing.assert_frame_equal(
        table[ANOVA_COLUMNS], reference, check_exact=False, rtol=RTOL, check_dtype=False
    )
    assert table["replicate"].tolist() == list(range(5)) and table["defined"].all()


def test_f_mauchly_and_gg_correction_agree_with_pingouin_an_independent_implementation():
    pg = pytest.importorskip("pingouin")
    y = heterogeneous(np.random.default_rng(23), 8, 15, 5)
    batch = batch_rm_anova(y)
    for r in range(y.shape[0]):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # pingouin's pandas deprecation warnings
            ref = pg.rm_anova(
                data=long_table(y[r]),
                dv="value",
                within="condition",
                subject="participant",
                correction=True,
                effsize="ng2",
            ).iloc[0]
        got = batch.row(r)
        pairs = [
            ("F", "F"),
            ("p", "p_unc"),
            ("W", "W_spher"),
            ("mauchly_p", "p_spher"),
            ("eps_gg", "eps"),
            ("ng2", "ng2"),
        ]
        for ours, theirs in pairs:
            np.testing.assert_allclose(got[ours], ref[theirs], rtol=1e-9, err_msg=f"{r} {ours}")
        gg_p = stats.f.sf(got["F"], 4 * got["eps_gg"], 56 * got["eps_gg"])
        np.testing.assert_allclose(gg_p, ref["p_GG_corr"], rtol=1e-9)
        if got["correction"] == "GG":
            assert got["p_corr"] == pytest.approx(ref["p_GG_corr"], rel=1e-9)
