"""Who is analysed: participants left out of a measure are listed with the reason, outcome ids
must match the respondents, and ids such as ``NA`` stay ids when read from CSV."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.errors import DataError
from analysis.pipeline import analyze
from analysis.questionnaires import MissingItemError
from analysis.report import write_report
from analysis.tables import read_table

TLX = ("mental", "physical", "temporal", "performance", "effort", "frustration")
CONDS = ("A", "B", "C")


def tlx_rows(ids: list[str], weighted: dict[str, tuple[str, ...]], seed: int = 4) -> pd.DataFrame:
    """NASA-TLX ratings of `ids` in every condition; the weights only for the conditions
    `weighted[participant]` names."""
    rng = np.random.default_rng(seed)
    rows = []
    for p in ids:
        for k, c in enumerate(CONDS):
            for item in TLX:
                rows.append((p, c, "tlx", item, int(rng.integers(0, 21)) * 5))
            if c in weighted.get(p, ()):
                w = rng.permutation([5, 4, 3, 2, 1, 0]) if k % 2 else [5, 4, 3, 2, 1, 0]
                for item, v in zip(TLX, w):
                    rows.append((p, c, "tlx_weights", item, int(v)))
    return pd.DataFrame(
        rows, columns=["participant", "condition", "questionnaire", "item", "value"]
    )


def test_participants_without_weights_are_listed_as_left_out_of_tlx_weighted(tmp_path: Path):
    ids = [f"P{i}" for i in range(1, 9)]
    weighted = {p: CONDS for p in ids[:5]} | {"P6": ("A", "B")}  # P7, P8: none; P6: no C
    res = analyze(tlx_rows(ids, weighted))
    left = res.dropped.loc[res.dropped["measure"] == "tlx_weighted"].set_index("participant")
    assert sorted(left.index) == ["P6", "P7", "P8"]
    assert left.loc["P7", "reason"] == (
        "no value in any condition (tlx answered without tlx_weights in every condition)"
    )
    assert left.loc["P6", "reason"] == (
        "incomplete: no row for C (tlx answered without tlx_weights in C)"
    )
    anova = res.anova.set_index("measure")
    assert anova.loc["tlx_weighted", "n_subjects"] == 5
    assert anova.loc["tlx_overall", "n_subjects"] == 8
    assert set(res.dropped["measure"]) == {"tlx_weighted"}  # nobody else is left out
    md = write_report(res, tmp_path)["report_md"].read_text()
    assert "None: every analysed participant" not in md
    assert "| tlx_weighted | P8 | no value in any condition" in md


def test_a_participant_without_any_value_of_a_measure_is_listed():
    ids = ["P1", "P2", "P3", "P4"]
    data = tlx_rows(ids, {})
    outcomes = pd.DataFrame(
        [
            (p, c, "iou", 0.5 + 0.1 * k + 0.01 * j)
            for j, p in enumerate(ids[:3])
            for k, c in enumerate(CONDS)
        ],
        columns=["participant", "condition", "measure", "value"],
    )
    outcomes.loc[outcomes["participant"] == "P2", "value"] += [0.03, -0.02, 0.04]
    res = analyze(data, outcomes=outcomes)
    left = res.dropped.loc[res.dropped["measure"] == "iou"]
    assert left[["participant", "reason"]].values.tolist() == [["P4", "no value in any condition"]]


def test_outcome_ids_that_match_no_respondent_are_an_error():
    data = tlx_rows(["P01", "P02", "P03"], {})
    out = pd.DataFrame(
        {
            "participant": ["P01", "p02", "P3"],
            "condition": ["A", "A", "A"],
            "measure": "iou",
            "value": [0.5, 0.6, 0.7],
        }
    )
    with pytest.raises(
        DataError,
        match=r"outcome participant ids \['p02', 'P3'\] match no questionnaire respondent "
        r"\(known: 'P01', 'P02', 'P03'\)",
    ):
        analyze(data, outcomes=out)
    typo = out.assign(participant=["P01", "P02", "P03"], condition=["A", "b", "C"])
    with pytest.raises(DataError, match=r"outcome conditions \['b'\] match no questionnaire"):
        analyze(data, outcomes=typo)
    numeric = out.assign(participant=[1, 2, 3])  # ids of another type never match silently
    with pytest.raises(DataError, match=r"outcome participant ids \[1, 2, 3\]"):
        analyze(data, outcomes=numeric)
    assert analyze(None, outcomes=out).scores["participant"].nunique() == 3  # alone: fine


def test_ids_na_and_none_are_ids_when_read_from_csv(tmp_path: Path):
    ids = ["NA", "None", "null", "P4"]
    data = tlx_rows(ids, {})
    path = tmp_path / "responses.csv"
    data.to_csv(path, index=False)
    read = read_table(path, "responses")
    assert read["participant"].drop_duplicates().tolist() == ids
    res = analyze(read)
    assert sorted(res.scores["participant"].unique()) == sorted(ids)
    assert res.anova.set_index("measure").loc["tlx_overall", "n_subjects"] == 4

    outcomes = pd.DataFrame(
        [(p, c, "iou", 0.1 * k + 0.01 * j) for j, p in enumerate(ids) for k, c in enumerate(CONDS)],
        columns=["participant", "condition", "measure", "value"],
    )
    outcomes.loc[outcomes["participant"] == "NA", "value"] += [0.02, -0.01, 0.03]
    outcomes.to_csv(tmp_path / "outcomes.csv", index=False)
    res = analyze(read, outcomes=read_table(tmp_path / "outcomes.csv", "outcomes"))
    assert res.anova.set_index("measure").loc["iou", "n_subjects"] == 4


def test_a_missing_value_is_still_missing_and_an_empty_id_is_an_error(tmp_path: Path):
    path = tmp_path / "r.csv"
    path.write_text("participant,condition,questionnaire,item,value\nNA,A,understanding,q1,NA\n")
    with pytest.raises(MissingItemError, match="participant 'NA'"):
        analyze(read_table(path, "responses"))
    path.write_text("participant,condition,questionnaire,item,value\n,A,understanding,q1,3\n")
    with pytest.raises(DataError, match="empty participant in the responses row"):
        analyze(read_table(path, "responses"))
    out = tmp_path / "o.csv"
    out.write_text("participant,condition,measure,value\nP1,,iou,0.5\n")
    with pytest.raises(DataError, match="empty condition in the outcomes row"):
        analyze(None, outcomes=read_table(out, "outcomes"))
    with pytest.raises(DataError, match="outcomes file not found"):
        read_table(tmp_path / "nothing.csv", "outcomes")
    with pytest.raises(DataError, match="unknown table kind 'x'; accepted: responses"):
        read_table(path, "x")
