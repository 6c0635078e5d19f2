"""batch_posthoc / batch_adjust_p against analysis.posthoc and statsmodels, replicate by replicate."""

from __future__ import annotations

import gc
from collections.abc import Iterator

import numpy as np
import pandas as pd
import pytest
from stats_tables import long_table
from statsmodels.stats.multitest import multipletests

from analysis.batch_posthoc import batch_adjust_p, batch_posthoc
from analysis.errors import AnalysisError, DataError
from analysis.posthoc import POSTHOC_COLUMNS, posthoc

RTOL = 1e-10
REPLICATES = {"bonf": 60, "holm": 30, "none": 60}


@pytest.fixture(autouse=True)
def frozen_heap() -> Iterator[None]:
    """statsmodels' Holm (the reference here) runs gc.collect() on every call, 0.1-0.5 s in a
    test process; with the heap that exists before the test frozen it takes microseconds."""
    gc.freeze()
    yield
    gc.unfreeze()


PAIR_FIELDS = ["diff", "ci_low", "ci_high", "t", "p_unc", "p_adj", "dz"]


def assert_matches_posthoc(y: np.ndarray, padjust: str) -> None:
    batch = batch_posthoc(y, padjust=padjust)
    labels = np.array([f"C{j}" for j in range(y.shape[2])])
    for r in range(y.shape[0]):
        ref = posthoc(long_table(y[r]), "value", "condition", "participant", padjust=padjust)
        assert ref["A"].tolist() == labels[batch.i].tolist(), "pair order"
        assert ref["B"].tolist() == labels[batch.j].tolist(), "pair order"
        assert (ref["df"] == batch.df).all()
        for c, actual in [("mean_A", batch.mean_a[r]), ("mean_B", batch.mean_b[r])] + [
            (c, getattr(batch, c)[r]) for c in PAIR_FIELDS
        ]:
            np.testing.assert_allclose(
                actual,
                ref[c].to_numpy(dtype=float),
                rtol=RTOL,
                atol=0,
                equal_nan=True,
                err_msg=f"replicate {r}, {c}, padjust {padjust}",
            )


@pytest.mark.parametrize("padjust", ["bonf", "holm", "none"])
def test_every_replicate_matches_posthoc(padjust):
    rng, r = np.random.default_rng(31), REPLICATES[padjust]
    y = rng.normal(size=(r, 12, 5)) * rng.uniform(0.3, 3.0, size=(r, 1, 5))
    y += 0.4 * np.arange(5) + rng.normal(size=(r, 12, 1))
    assert_matches_posthoc(y, padjust)


@pytest.mark.parametrize("padjust", ["bonf", "holm"])
def test_ties_and_constant_differences_match_posthoc_including_infinite_and_nan_t(padjust):
    rng, third = np.random.default_rng(32), REPLICATES[padjust] // 3
    y = rng.integers(1, 6, size=(3 * third, 6, 4)).astype(float)  # 5-point answers: ties
    y[:third, :, 1] = y[:third, :, 0] + 1.0  # constant non-zero difference: t = -inf, p = 0
    y[third : 2 * third, :, 3] = y[third : 2 * third, :, 2]  # identical columns: t = NaN
    batch = batch_posthoc(y, padjust=padjust)
    assert np.isinf(batch.t[:third, 0]).all() and np.isnan(batch.t[third : 2 * third, -1]).all()
    assert_matches_posthoc(y, padjust)


def test_two_conditions_give_one_pair():
    y = np.random.default_rng(33).normal(size=(15, 8, 2))
    batch = batch_posthoc(y)
    assert batch.p_adj.shape == (15, 1)
    np.testing.assert_array_equal(batch.p_adj, batch.p_unc)  # one test: nothing to adjust
    assert_matches_posthoc(y, "bonf")


@pytest.mark.parametrize(("padjust", "method"), [("bonf", "bonferroni"), ("holm", "holm")])
def test_adjusted_p_values_equal_statsmodels_per_row_with_ties_and_nan(padjust, method):
    rng = np.random.default_rng(34)
    p = rng.uniform(0.0, 0.3, size=(4 * REPLICATES[padjust], 10))
    p[::3, 2] = p[::3, 5]  # ties
    p[::7, 4] = np.nan
    got = batch_adjust_p(p, padjust)
    for r in range(p.shape[0]):
        ref = multipletests(p[r], method=method)[1]
        np.testing.assert_allclose(got[r], ref, rtol=1e-15, equal_nan=True, err_msg=f"row {r}")


def test_holm_is_monotone_in_the_raw_p_values_and_never_below_them():
    p = np.random.default_rng(35).uniform(size=(50, 6))
    adj = batch_adjust_p(p, "holm")
    order = np.argsort(p, axis=1)
    assert (np.diff(np.take_along_axis(adj, order, axis=1), axis=1) >= 0).all()
    assert (adj >= p).all() and (adj <= 1).all()


def test_unknown_padjust_is_rejected_with_the_accepted_methods():
    with pytest.raises(AnalysisError, match=r"padjust must be one of 'bonf'.*'holm'.*got 'fdr'"):
        batch_posthoc(np.ones((2, 4, 3)), padjust="fdr")
    with pytest.raises(AnalysisError, match=r"padjust must be one of"):
        batch_adjust_p(np.ones((2, 3)), "sidak")


def test_bad_values_are_rejected_as_by_the_batch_anova():
    y = np.zeros((2, 4, 3))
    y[1, 0, 0] = np.nan
    with pytest.raises(DataError, match=r"non-finite value.*\(1, 0, 0\)"):
        batch_posthoc(y)
    with pytest.raises(DataError, match=r"got shape \(4, 3\)"):
        batch_posthoc(np.zeros((4, 3)))


def test_the_table_of_a_batch_stacks_the_posthoc_tables_of_its_replicates():
    y = np.random.default_rng(36).normal(size=(4, 7, 4))
    labels = ["C0", "C1", "C2", "C3"]
    table = batch_posthoc(y).to_frame(labels)
    assert table.columns.tolist() == ["replicate", *POSTHOC_COLUMNS]
    reference = pd.concat(
        [posthoc(long_table(y[r]), "value", "condition", "participant") for r in range(4)],
        ignore_index=True,
    )
    pd.testing.assert_frame_equal(
        table[POSTHOC_COLUMNS], reference, check_exact=False, rtol=RTOL, check_dtype=False
    )
    assert table["replicate"].tolist() == np.repeat(np.arange(4), 6).tolist()
    with pytest.raises(AnalysisError, match=r"conditions must name the 4 conditions"):
        batch_posthoc(y).to_frame(labels[:3])
