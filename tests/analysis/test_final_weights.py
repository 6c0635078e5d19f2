"""Weighted NASA-TLX from weights asked once at the end (`analysis.with_final_weights`): each
condition's weighted score uses the participant's final weights; participants without them
are left out of tlx_weighted and listed; bad final weights are refused."""

from __future__ import annotations

import pandas as pd
import pytest

from analysis import DataError, MissingItemError, WeightsError, analyze, with_final_weights

ITEMS = ("mental", "physical", "temporal", "performance", "effort", "frustration")
CONDS = ("A", "B", "C")
# ratings[participant][condition] in ITEMS order (0..100, step 5)
RATINGS = {
    "P1": {
        "A": (50, 20, 35, 10, 60, 5),
        "B": (80, 40, 55, 30, 70, 25),
        "C": (20, 10, 15, 5, 25, 0),
    },
    "P2": {
        "A": (40, 60, 30, 20, 50, 10),
        "B": (70, 65, 45, 35, 75, 30),
        "C": (30, 15, 10, 5, 20, 5),
    },
    "P3": {
        "A": (55, 25, 40, 15, 45, 20),
        "B": (65, 35, 50, 25, 60, 35),
        "C": (25, 20, 20, 10, 30, 10),
    },
}
# the 15 pairwise comparisons, once at the end (tallies, sum 15); P3 gave none
WEIGHTS = {"P1": (5, 1, 3, 2, 4, 0), "P2": (2, 5, 1, 3, 4, 0)}
# by hand: sum(weight * rating) / 15
EXPECTED = {
    ("P1", "A"): (5 * 50 + 1 * 20 + 3 * 35 + 2 * 10 + 4 * 60 + 0 * 5) / 15,  # 635 / 15
    ("P1", "B"): (5 * 80 + 1 * 40 + 3 * 55 + 2 * 30 + 4 * 70 + 0 * 25) / 15,  # 945 / 15
    ("P1", "C"): (5 * 20 + 1 * 10 + 3 * 15 + 2 * 5 + 4 * 25 + 0 * 0) / 15,  # 265 / 15
    ("P2", "A"): (2 * 40 + 5 * 60 + 1 * 30 + 3 * 20 + 4 * 50 + 0 * 10) / 15,  # 670 / 15
    ("P2", "B"): (2 * 70 + 5 * 65 + 1 * 45 + 3 * 35 + 4 * 75 + 0 * 30) / 15,  # 915 / 15
    ("P2", "C"): (2 * 30 + 5 * 15 + 1 * 10 + 3 * 5 + 4 * 20 + 0 * 5) / 15,  # 240 / 15
}


def responses() -> pd.DataFrame:
    rows = [
        (p, c, "tlx", item, str(v), CONDS.index(c) + 1)
        for p, by_cond in RATINGS.items()
        for c, values in by_cond.items()
        for item, v in zip(ITEMS, values)
    ]
    columns = ["participant", "condition", "questionnaire", "item", "value", "order_position"]
    return pd.DataFrame(rows, columns=columns)


def final(weights: dict[str, tuple[int, ...]] = WEIGHTS) -> pd.DataFrame:
    rows = [(p, "tlx_weights", item, w) for p, ws in weights.items() for item, w in zip(ITEMS, ws)]
    return pd.DataFrame(rows, columns=["participant", "questionnaire", "item", "value"])


def test_weighted_tlx_per_condition_uses_the_final_weights_and_lists_who_has_none():
    resp, fin = responses(), final()
    before = (resp.copy(), fin.copy())
    result = analyze(resp, final_responses=fin)
    pd.testing.assert_frame_equal(resp, before[0])  # inputs untouched
    pd.testing.assert_frame_equal(fin, before[1])
    weighted = result.scores.loc[result.scores["measure"] == "tlx_weighted"]
    got = {(r.participant, r.condition): r.value for r in weighted.itertuples()}
    assert got.keys() == EXPECTED.keys()
    for key, value in EXPECTED.items():
        assert got[key] == pytest.approx(value, abs=1e-12)
    # the raw TLX is untouched by the weights: the mean of the six ratings
    raw = result.scores.loc[result.scores["measure"] == "tlx_overall"]
    p3b = raw.loc[(raw["participant"] == "P3") & (raw["condition"] == "B"), "value"].item()
    assert p3b == pytest.approx(sum(RATINGS["P3"]["B"]) / 6)
    # P3 is left out of tlx_weighted, and says why; nobody else is
    left = result.dropped.loc[result.dropped["measure"] == "tlx_weighted"]
    assert left["participant"].tolist() == ["P3"]
    assert "tlx answered without tlx_weights in every condition" in left["reason"].item()
    # tested per condition on the two participants who have weights
    anova = result.anova.set_index("measure")
    assert anova.loc["tlx_weighted", "n_subjects"] == 2
    assert "tlx_weights answered once at the end" in result.final_notes[0]


def test_the_joined_responses_hold_one_copy_of_the_weights_per_rated_condition():
    joined = with_final_weights(responses(), final())
    w = joined.loc[joined["questionnaire"] == "tlx_weights"]
    assert len(w) == 2 * 3 * 6  # P1, P2 x conditions x items
    p2c = w.loc[(w["participant"] == "P2") & (w["condition"] == "C")]
    assert dict(zip(p2c["item"], p2c["value"])) == dict(zip(ITEMS, map(float, WEIGHTS["P2"])))
    assert set(p2c["order_position"]) == {3}  # the condition's own position
    # no weights questionnaire at the end: the responses come back unchanged (but validated)
    ueq_only = pd.DataFrame(
        {"participant": ["P1"], "questionnaire": ["understanding"], "item": ["q1"], "value": [3]}
    )
    assert len(with_final_weights(responses(), ueq_only)) == len(responses())


def test_bad_final_weights_are_refused_with_the_final_condition_named():
    wrong = final({"P1": (5, 1, 3, 2, 4, 1), "P2": WEIGHTS["P2"]})  # sums to 16
    with pytest.raises(
        WeightsError, match=r"weights sum to 16, not 15 for participant 'P1', condition 'final'"
    ):
        analyze(responses(), final_responses=wrong)
    short = final().iloc[:-1]  # P2 lacks frustration
    with pytest.raises(
        MissingItemError,
        match=r"missing item 'frustration' for participant 'P2', condition 'final'",
    ):
        with_final_weights(responses(), short)
    with pytest.raises(DataError, match=r"final responses lack the columns \['item'\]"):
        with_final_weights(responses(), final().drop(columns="item"))


def test_weights_given_per_condition_and_at_the_end_are_refused():
    per_condition = final({"P1": WEIGHTS["P1"]}).assign(condition="A", order_position=1)
    both = pd.concat([responses(), per_condition[responses().columns]], ignore_index=True)
    with pytest.raises(DataError, match=r"\['P1'\] gave tlx_weights both after the conditions"):
        with_final_weights(both, final())


def test_surfstudy_analyze_reads_the_exported_final_weights(tmp_path, capsys):
    """Through the CSV files a study exports (final_responses.csv with its simulated column):
    the report has tlx_weighted and lists P3 as left out of it."""
    import argparse

    from analysis import cli as analysis_cli

    responses().assign(simulated=True).to_csv(tmp_path / "responses.csv", index=False)
    final().assign(simulated=True).to_csv(tmp_path / "final_responses.csv", index=False)
    parser = argparse.ArgumentParser()
    analysis_cli.add_arguments(parser)
    args = parser.parse_args([str(tmp_path), "--out", str(tmp_path / "report")])
    assert analysis_cli.run(args) == 0
    capsys.readouterr()
    md = (tmp_path / "report" / "report.md").read_text(encoding="utf-8")
    left = md[md.index("## Participants left out") :]
    left = left[: left.index("\n## ", 4)]
    assert "tlx_weighted" in left and "P3" in left and "P1" not in left
