"""The simulated participants' parts: parameters, seeds, screen geometry, the answer model."""

from __future__ import annotations

import hashlib
from dataclasses import replace

import numpy as np
import pytest

from analysis.questionnaires import builtin_questionnaire
from interfaces import get_condition, look_at_camera
from study.simulated import (
    Experience,
    SimulationParams,
    SimulationParamsError,
    Traits,
    answer_questionnaire,
    constructs,
    derive_seed,
    sample_demographics,
)
from study.simulated.screen import crop_rectangles, in_view, pick

PARAMS = SimulationParams()
NEUTRAL = Traits(general=0.0, construct={}, speed_factor=1.0)


# ----------------------------------------------------------------------------- parameters
def test_defaults_from_an_empty_or_missing_block() -> None:
    assert SimulationParams.from_mapping(None) == PARAMS
    assert SimulationParams.from_mapping({}) == PARAMS
    p = SimulationParams.from_mapping(
        {"behaviour": {"max_taps": 20}, "responses": {"coefficients": {"mental_hmd": 2.0}}}
    )
    assert p.behaviour.max_taps == 20 and p.behaviour.planned_taps == 6
    assert p.responses.coefficients["mental_hmd"] == 2.0
    assert (
        p.responses.coefficients["physical_work"] == PARAMS.responses.coefficients["physical_work"]
    )


@pytest.mark.parametrize(
    ("block", "message"),
    [
        ([1, 2], "simulation must be a mapping"),
        ({"behavior": {}}, r"simulation\.behavior is not a parameter group; accepted: behaviour"),
        ({"behaviour": 3}, r"simulation\.behaviour must be a mapping"),
        ({"behaviour": {"taps": 3}}, r"simulation\.behaviour\.taps is not a parameter"),
        (
            {"behaviour": {"max_taps": -1}},
            r"simulation\.behaviour\.max_taps must be a non-negative",
        ),
        ({"behaviour": {"max_taps": 2.5}}, r"simulation\.behaviour\.max_taps must be a non-neg"),
        ({"behaviour": {"max_taps": 2}}, r"max_taps must be >= planned_taps >= 1; got 2 and 6"),
        ({"behaviour": {"press_force_n": 2.0}}, "must exceed the 3 N contact threshold"),
        ({"behaviour": {"satisfied_iou": 1.5}}, r"satisfied_iou must be in \(0, 1\]"),
        ({"timing": {"intro_s": "long"}}, r"simulation\.timing\.intro_s must be a finite number"),
        ({"timing": {"tap_s": 1.0}}, r"simulation\.timing\.tap_s is not a parameter"),
        ({"timing": {"look_s": -2}}, r"simulation\.timing\.look_s must be >= 0"),
        ({"timing": {"look_s": float("nan")}}, "must be a finite number"),
        ({"timing": {"practice": 0.5}}, r"simulation\.timing\.practice must be < 0.2"),
        ({"responses": {"coefficients": {"x": 1}}}, r"coefficients\.x is not a coefficient"),
        ({"responses": {"coefficients": 1}}, r"coefficients must be a mapping"),
        ({"responses": {"item_sd": True}}, r"item_sd must be a finite number"),
    ],
)
def test_bad_parameters_name_their_key(block: object, message: str) -> None:
    with pytest.raises(SimulationParamsError, match=message):
        SimulationParams.from_mapping(block)  # type: ignore[arg-type]


def test_a_protocol_with_a_bad_simulation_block_is_refused(tmp_path) -> None:
    from study import ProtocolError, load_protocol

    text = tmp_path / "x.yaml"
    text.write_text(
        "kind: study\ntitle: t\nworkpiece: chair\ntarget: seat_area\nconditions: [T-T, R-X]\n"
        "simulation:\n  behaviour:\n    max_tapz: 3\n"
    )
    with pytest.raises(ProtocolError, match=r"simulation\.behaviour\.max_tapz"):
        load_protocol(text)


# ----------------------------------------------------------------------------- seeds, people
def test_seeds_come_from_names_not_from_order() -> None:
    a = derive_seed(7, "P01", "T-T")
    assert a == derive_seed(7, "P01", "T-T")
    digest = hashlib.sha256(b"7\x1fP01\x1fT-T").digest()
    assert a == int.from_bytes(digest[:8], "big") >> 1
    others = {
        derive_seed(7, "P01", "R-X"),
        derive_seed(7, "P02", "T-T"),
        derive_seed(8, "P01", "T-T"),
    }
    assert a not in others and len(others) == 3
    assert 0 <= a < 2**63


def test_sampled_demographics_look_like_the_papers_samples() -> None:
    demo = [sample_demographics(derive_seed(0, f"P{i:02d}", "demo")) for i in range(400)]
    ages = np.array([d["age"] for d in demo])
    assert (
        24 < ages.mean() < 26.5 and 2 < ages.std() < 4.5 and ages.min() >= 19 and ages.max() <= 35
    )
    female = np.mean([d["gender"] == "female" for d in demo])
    assert 0.1 < female < 0.3
    assert {d["sanding_experience"] for d in demo} == {"none"}


def test_traits_are_seeded_and_vary_between_people() -> None:
    a, b = Traits.sample(PARAMS, 1), Traits.sample(PARAMS, 2)
    assert a == Traits.sample(PARAMS, 1) and a != b
    forces = [Traits.sample(PARAMS, s).press_force_n for s in range(300)]
    assert abs(np.mean(forces) - PARAMS.behaviour.press_force_n) < 0.5
    assert min(forces) > 3.0  # every person presses above the contact threshold


# ----------------------------------------------------------------------------- screen
CAM = look_at_camera(
    (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), fov_deg=(60.0, 45.0), width=600, up=(0, 1, 0)
)


def test_a_tap_picks_the_visible_point_nearest_to_it() -> None:
    front = np.array([[0.0, 0.0, 0.1], [0.05, 0.0, 0.1]])
    behind = np.array([[0.001, 0.0, -0.3]])  # the same pixel, hidden behind the front layer
    cloud = np.vstack([behind, front])
    uv, _ = CAM.project(front[:1])
    assert pick(CAM, cloud, uv[0] + [2.0, 0.0], radius_px=10) == 1
    uv2, _ = CAM.project(front[1:])
    assert pick(CAM, cloud, uv2[0], radius_px=10) == 2
    assert pick(CAM, cloud, np.array([5.0, 5.0]), radius_px=10) is None  # a miss


def test_in_view_is_the_image_with_a_margin() -> None:
    pts = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 2.0]])
    assert in_view(CAM, pts).tolist() == [True, False, False]


def test_crop_rectangles_remove_what_lies_outside_the_intent() -> None:
    g = np.linspace(-0.4, 0.4, 81)
    xx, yy = np.meshgrid(g, g)
    verts = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)])
    intent = (np.abs(verts[:, 0]) < 0.15) & (np.abs(verts[:, 1]) < 0.1)
    rects = crop_rectangles(CAM, verts, ~intent, margin_px=4, sd_px=3, rng=np.random.default_rng(0))
    assert 2 <= len(rects) <= 5
    uv, _ = CAM.project(verts)
    marked = np.zeros(len(verts), bool)
    for u0, v0, u1, v1 in rects:
        assert 0 <= u0 < u1 <= CAM.width and 0 <= v0 < v1 <= CAM.height
        marked |= (uv[:, 0] >= u0) & (uv[:, 0] <= u1) & (uv[:, 1] >= v0) & (uv[:, 1] <= v1)
    visible = in_view(CAM, verts)
    off = ~intent & visible
    assert marked[off].mean() > 0.95  # nearly everything outside is removed
    assert marked[intent].mean() < 0.1  # little of the intended area
    assert (
        crop_rectangles(
            CAM,
            verts,
            np.zeros(len(verts), bool),
            margin_px=4,
            sd_px=3,
            rng=np.random.default_rng(0),
        )
        == []
    )


# ----------------------------------------------------------------------------- answers
def _exp(name: str, **kw: float) -> Experience:
    base = dict(deployed=True, coverage=0.9, off_target_m2=0.002, time_s=200.0, updates_seen=6)
    base.update(kw)
    return Experience(condition=get_condition(name), **base)  # type: ignore[arg-type]


def _mean_answer(q: str, exp: Experience, n: int = 300, item: str | None = None) -> float:
    qq = builtin_questionnaire(q)
    items = [item] if item else list(qq.items)
    rng = np.random.default_rng(0)
    vals = [
        np.mean(list(answer_questionnaire(qq, items, exp, NEUTRAL, PARAMS.responses, rng).values()))
        for _ in range(n)
    ]
    return float(np.mean(vals))


def test_answers_lie_on_the_scale_and_reversed_items_are_mirrored() -> None:
    ueq = builtin_questionnaire("ueq")
    happy = Traits(general=4.0, construct={}, speed_factor=1.0)
    rng = np.random.default_rng(1)
    ans = answer_questionnaire(ueq, ueq.items, _exp("T-T"), happy, PARAMS.responses, rng)
    assert set(ans) == set(ueq.items)
    assert all(v in range(1, 8) for v in ans.values())
    rev = [ans[i] for i in ueq.reversed_items]
    plain = [
        ans[i]
        for i in ueq.items
        if i not in ueq.reversed_items and i not in ("3", "10", "15", "26", "6", "7")
    ]
    assert np.mean(rev) < 3 < 5 < np.mean(plain)
    tlx = builtin_questionnaire("tlx")
    vals = answer_questionnaire(tlx, tlx.items, _exp("R-X"), NEUTRAL, PARAMS.responses, rng)
    assert all(v % 5 == 0 and 0 <= v <= 100 for v in vals.values())
    with pytest.raises(ValueError, match="has no items"):
        answer_questionnaire(tlx, ["speed"], _exp("R-X"), NEUTRAL, PARAMS.responses, rng)


def test_tlx_weights_are_fifteen_pairwise_choices() -> None:
    w = builtin_questionnaire("tlx_weights")
    rng = np.random.default_rng(2)
    heavy = _exp("R-X", work_nm=200.0)
    for _ in range(20):
        ans = answer_questionnaire(w, w.items, heavy, NEUTRAL, PARAMS.responses, rng)
        assert sum(ans.values()) == 15 and all(0 <= v <= 5 for v in ans.values())
    # the more physical the session, the more often physical demand wins its comparisons
    light = _exp("T-T", taps=6)
    mean_w = [
        np.mean(
            [
                answer_questionnaire(w, ["physical"], e, NEUTRAL, PARAMS.responses, rng)["physical"]
                for _ in range(100)
            ]
        )
        for e in (light, heavy)
    ]
    assert mean_w[1] > mean_w[0] + 1


def test_what_happened_moves_the_answers() -> None:
    calm = _exp("R-H", strokes=3, work_nm=15.0)
    assert _mean_answer("tlx", replace(calm, validation_failures=2), item="frustration") > (
        _mean_answer("tlx", calm, item="frustration") + 10
    )
    assert _mean_answer("tlx", replace(calm, work_nm=60.0), item="physical") > (
        _mean_answer("tlx", calm, item="physical") + 15
    )
    assert _mean_answer("tlx", replace(calm, coverage=0.3), item="performance") > (
        _mean_answer("tlx", calm, item="performance") + 10
    )
    assert _mean_answer("tlx", replace(calm, time_s=600.0), item="temporal") > (
        _mean_answer("tlx", calm, item="temporal") + 5
    )
    assert _mean_answer("understanding", replace(calm, updates_seen=20)) > _mean_answer(
        "understanding", replace(calm, updates_seen=1)
    )


def _typical(name: str) -> Experience:
    """A session as the behaviour model typically produces it under the condition."""
    cond = get_condition(name)
    robot = cond.input_device == "robot"
    return _exp(
        name,
        strokes=4 if robot else 0,
        work_nm=4 * 0.3 * 10.0 if robot else 0.0,
        taps=0 if robot else 8,
        head_turns=3 if cond.input_device == "hmd" else 0,
        updates_seen=0 if not cond.gives_feedback else 6,
        coverage=0.9,
        perceived_match=None if not cond.gives_feedback else 0.85,
    )


def test_default_parameters_reproduce_the_direction_of_the_chair_findings() -> None:
    chair = ["R-X", "R-H", "H-H", "R-T", "T-T"]
    tlx = {c: _mean_answer("tlx", _typical(c)) for c in chair}
    quesi = {c: _mean_answer("quesi", _typical(c)) for c in chair}
    und = {c: _mean_answer("understanding", _typical(c)) for c in chair}
    assert min(tlx, key=tlx.get) == "T-T"
    assert max(quesi, key=quesi.get) == "T-T"
    assert min(und, key=und.get) == "R-X"


def test_default_parameters_reproduce_the_direction_of_the_box_findings() -> None:
    box = ["R-H/D", "R-H/M", "R-X", "R-H", "H-H"]
    physical = {c: _mean_answer("tlx", _typical(c), item="physical") for c in box}
    und = {c: _mean_answer("understanding", _typical(c)) for c in box}
    assert min(physical, key=physical.get) == "H-H"
    assert min(und, key=und.get) == "R-X"


def test_constructs_use_the_condition_properties() -> None:
    a = constructs(_typical("T-T"), PARAMS.responses)
    b = constructs(replace(_typical("T-T"), condition=get_condition("H-H")), PARAMS.responses)
    assert b["mental"] > a["mental"] and b["novelty"] > a["novelty"]
    assert b["familiarity"] < a["familiarity"]


def test_crop_rectangles_remove_patches_inside_the_intended_area() -> None:
    # The box's corner protectors: off-intent patches at the four corners of the intended
    # area, inside its bounding rectangle. One rectangle around all of them would cover the
    # whole intent; a person draws one around each (the pipeline's crop removes them too).
    xx, yy = np.meshgrid(np.linspace(-0.3, 0.3, 121), np.linspace(-0.1, 0.1, 41))
    verts = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)])
    corner = (np.abs(verts[:, 0]) > 0.25) & (np.abs(verts[:, 1]) > 0.05)
    intent = ~corner
    off = corner
    rng = np.random.default_rng(0)
    uv, _ = CAM.project(verts)
    marked = np.zeros(len(verts), bool)
    for _ in range(8):  # the participant's edits: one rectangle, then look again
        rects = crop_rectangles(CAM, verts[~marked], off[~marked], margin_px=4, sd_px=3, rng=rng)
        if not rects:
            break
        u0, v0, u1, v1 = rects[0]
        marked |= (uv[:, 0] >= u0) & (uv[:, 0] <= u1) & (uv[:, 1] >= v0) & (uv[:, 1] <= v1)
    assert marked[corner].mean() > 0.95, "the corner patches stay"
    assert marked[intent].mean() < 0.1  # little of the intended area goes
