"""Questionnaire pages: what each asks, in which order, and which submits are refused."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from interfaces.web import AnswerError, check_answers, page_spec

DATA = Path(__file__).parents[3] / "analysis" / "questionnaires" / "data"


def test_tlx_is_six_sliders_0_100_step_5_with_anchors():
    spec = page_spec("tlx")
    assert spec["kind"] == "slider" and (spec["min"], spec["max"], spec["step"]) == (0, 100, 5)
    names = [i["name"] for i in spec["items"]]
    assert names == ["mental", "physical", "temporal", "performance", "effort", "frustration"]
    perf = spec["items"][3]
    assert (perf["left"], perf["right"]) == ("Perfect", "Failure")


def test_tlx_weights_are_the_15_pairwise_comparisons_counted():
    spec = page_spec("tlx_weights")
    assert spec["kind"] == "pairs" and len(spec["pairs"]) == 15
    answers = {f"{a}|{b}": a for a, b in spec["pairs"]}  # always the first of the pair
    counts = check_answers(spec, answers)
    # mental comes first in 5 pairs, physical in 4, ... frustration in none
    assert counts == {
        "mental": 5.0,
        "physical": 4.0,
        "temporal": 3.0,
        "performance": 2.0,
        "effort": 1.0,
        "frustration": 0.0,
    }
    assert sum(counts.values()) == 15
    del answers["mental|physical"]
    with pytest.raises(AnswerError, match="1 comparison"):
        check_answers(spec, answers)


def test_ueq_is_26_semantic_differentials_in_the_definition_order_and_orientation():
    spec = page_spec("ueq")
    items = json.loads((DATA / "ueq.json").read_text())["items"]
    assert spec["kind"] == "differential" and len(spec["items"]) == 26
    for got, item in zip(spec["items"], items, strict=True):
        left, right = item["label"].split(" / ")
        assert (got["name"], got["left"], got["right"]) == (item["name"], left, right)
    assert (spec["items"][0]["left"], spec["items"][0]["right"]) == ("annoying", "enjoyable")
    assert (spec["min"], spec["max"]) == (1, 7)


@pytest.mark.parametrize("name", ["quesi", "understanding"])
def test_five_point_ratings(name):
    spec = page_spec(name)
    assert spec["kind"] == "rating" and (spec["min"], spec["max"], spec["step"]) == (1, 5, 1)


def test_incomplete_and_off_scale_submits_are_refused_by_name():
    spec = page_spec("tlx")
    full = {i["name"]: 50 for i in spec["items"]}
    assert check_answers(spec, full) == {k: 50.0 for k in full}
    with pytest.raises(AnswerError, match="1 unanswered: Effort"):
        check_answers(spec, {k: v for k, v in full.items() if k != "effort"})
    with pytest.raises(AnswerError, match=r"off the scale 0\.\.100 step 5: Mental demand=52"):
        check_answers(spec, {**full, "mental": 52})
    with pytest.raises(AnswerError, match="off the scale"):
        check_answers(spec, {**full, "mental": 105})
    with pytest.raises(AnswerError, match="object of item"):
        check_answers(spec, [1, 2])
    with pytest.raises(AnswerError, match="has no items"):
        page_spec("tlx", ["mental", "boredom"])
