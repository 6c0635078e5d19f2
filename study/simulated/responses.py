"""Questionnaire answers of a simulated participant from a latent model of what happened.

Each construct (mental demand, understanding, familiarity, ...) is a linear predictor in logit
units of the condition's properties (input device, display, timing, overlay) and of the
session's events (strokes and their work, taps and misses, head turns, feedback updates,
validation failures, errors, coverage reached, time). An answer to an item is

    z = construct + g * (participant tendency + session form) + participant trait + noise
    value = min + sigmoid(z) * (max - min), rounded to the scale's step

with g = -1 for the workload constructs (a well-disposed person reports less workload), +1
otherwise; reversed items are mirrored (min + max - value). docs/SIMULATION.md lists the
equations and their defaults.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from analysis.questionnaires import Questionnaire
from interfaces import Condition
from study.simulated.params import ResponseParams
from study.simulated.traits import Traits

__all__ = ["WORKLOAD", "Experience", "answer_questionnaire", "constructs"]

#: TLX constructs: higher = more workload (g = -1)
WORKLOAD = ("mental", "physical", "temporal", "performance", "effort", "frustration")

#: questionnaire subscale -> construct
_SUBSCALE = {
    ("quesi", "W"): "workload_low",
    ("quesi", "G"): "goal",
    ("quesi", "L"): "learnability",
    ("quesi", "F"): "familiarity",
    ("quesi", "E"): "error_free",
}


@dataclass
class Experience:
    """What the participant did and saw in one session (the response model's input)."""

    condition: Condition
    strokes: int = 0
    stroke_length_m: float = 0.0
    work_nm: float = 0.0
    taps: int = 0
    missed_taps: int = 0
    head_turns: int = 0
    updates_seen: int = 0
    perceived_match: float | None = None
    edits: int = 0
    validation_failures: int = 0
    errors_seen: int = 0
    approved: bool = False
    deployed: bool = False
    coverage: float = 0.0
    off_target_m2: float = 0.0
    time_s: float = 0.0

    @property
    def achieved(self) -> float:
        """How well the task seemed done (0..1): the deployed coverage, less what was sanded
        outside the target, blended with the perceived match where feedback showed one."""
        seen = self.coverage * (1.0 - min(1.0, self.off_target_m2 / 0.05)) if self.deployed else 0.0
        if self.perceived_match is None:
            return seen
        return 0.5 * seen + 0.5 * self.perceived_match


def constructs(exp: Experience, params: ResponseParams) -> dict[str, float]:
    """The latent value of every construct for this session (logit units)."""
    c = params.coefficients
    cond = exp.condition
    hmd_display = float(cond.feedback_display == "hmd")
    tablet_display = float(cond.feedback_display == "tablet+projector")
    robot_input = float(cond.input_device == "robot")
    hmd_input = float(cond.input_device == "hmd")
    tablet_input = float(cond.input_device == "tablet")
    feedback = float(cond.gives_feedback)
    continuous = float(cond.feedback_timing == "continuous")
    overlay = float(cond.model_overlay)
    minutes = exp.time_s / 60.0
    work = exp.work_nm / params.reference_work_nm
    achieved = exp.achieved
    retries = float(exp.validation_failures)
    errors = float(exp.errors_seen > 0)
    updates = float(min(exp.updates_seen, 20))
    inputs = float(exp.strokes + exp.taps)

    out: dict[str, float] = {}
    out["mental"] = (
        c["mental_base"]
        + c["mental_hmd"] * hmd_display
        + c["mental_tablet"] * tablet_display
        + c["mental_per_update"] * updates
        + c["mental_overlay"] * overlay
        + c["mental_head_turn"] * exp.head_turns
        + c["mental_robot_feedback"] * robot_input * feedback
    )
    out["physical"] = (
        c["physical_base"]
        + c["physical_work"] * work
        + c["physical_hmd_tap"] * exp.taps * hmd_input
    )
    out["temporal"] = c["temporal_base"] + c["temporal_per_min"] * minutes
    out["effort"] = (
        c["effort_base"]
        + c["effort_per_input"] * inputs
        + c["effort_hmd"] * max(hmd_display, hmd_input)
        + c["effort_work"] * work
    )
    out["frustration"] = (
        c["frustration_base"]
        + c["frustration_hmd"] * max(hmd_display, hmd_input)
        + c["frustration_per_retry"] * retries
        + c["frustration_per_miss"] * exp.missed_taps
        + c["frustration_error"] * errors
        + c["frustration_unachieved"] * (1.0 - achieved)
    )
    out["performance"] = (
        c["performance_base"]
        + c["performance_achieved"] * achieved
        + c["performance_retry"] * retries
        + c["performance_error"] * errors
    )
    out["understanding"] = (
        c["understanding_base"]
        + c["understanding_feedback"] * feedback
        + c["understanding_continuous"] * continuous
        + c["understanding_overlay"] * overlay
        + c["understanding_per_update"] * updates
        + c["understanding_achieved"] * (achieved - 0.5)
    )
    out["workload_low"] = -out["mental"] - c["intuitive_per_min"] * minutes
    out["goal"] = (
        c["goal_achieved"] * (achieved - 0.6) - c["goal_retry"] * retries - c["goal_error"] * errors
    )
    out["learnability"] = (
        c["learn_hmd"] * max(hmd_display, hmd_input)
        + c["learn_tablet"] * max(tablet_display, tablet_input)
        + c["learn_understanding"] * out["understanding"]
    )
    out["familiarity"] = (
        c["familiar_tablet"] * tablet_input
        + c["familiar_robot"] * robot_input
        + c["familiar_hmd"] * max(hmd_input, hmd_display)
    )
    out["error_free"] = -out["frustration"]
    out["attractiveness"] = 0.5 * out["goal"] + 0.5 * out["error_free"] + 0.3 * out["familiarity"]
    out["perspicuity"] = out["learnability"] + 0.3 * out["understanding"]
    out["efficiency"] = c["efficiency_per_min"] * (minutes - 4.0) + 0.5 * out["goal"]
    out["dependability"] = 0.6 * out["goal"] + 0.4 * out["error_free"]
    out["stimulation"] = (
        c["stimulation_hmd"] * max(hmd_display, hmd_input) + c["stimulation_robot"] * robot_input
    )
    out["novelty"] = (
        c["novelty_hmd"] * max(hmd_display, hmd_input) + c["novelty_tablet"] * tablet_input
    )
    return out


def _item_construct(q: Questionnaire, item: str) -> list[str]:
    if q.name in ("tlx", "tlx_weights") and item in WORKLOAD:
        return [item]
    if q.name == "understanding":
        return ["understanding"]
    for s in q.subscales:
        if item in s.items:
            key = (q.name, s.name)
            if key in _SUBSCALE:
                return [_SUBSCALE[key]]
            if s.name in ("attractiveness", "perspicuity", "efficiency", "dependability"):
                return [s.name]
            if s.name in ("stimulation", "novelty"):
                return [s.name]
            if s.name == "pragmatic":
                return ["perspicuity", "efficiency", "dependability"]
            if s.name == "hedonic":
                return ["stimulation", "novelty"]
    return ["goal", "attractiveness"]  # a questionnaire the model does not know: overall liking


def answer_questionnaire(
    q: Questionnaire,
    items: Sequence[str],
    exp: Experience,
    traits: Traits,
    params: ResponseParams,
    rng: np.random.Generator,
) -> dict[str, float]:
    """Answers to ``items`` of ``q`` (item -> value on its scale)."""
    latent = constructs(exp, params)
    unknown = [i for i in items if i not in q.items]
    if unknown:
        raise ValueError(
            f"questionnaire {q.name!r} has no items {unknown}; items: {', '.join(q.items)}"
        )
    if q.kind == "weights":
        return _weights(q, items, latent, traits, params, rng)
    form = float(rng.normal(0.0, params.session_sd))
    out: dict[str, float] = {}
    for item in items:
        names = _item_construct(q, item)
        value = 0.0
        for name in names:
            g = -1.0 if name in WORKLOAD else 1.0
            value += latent[name] + g * (traits.general + form) + traits.construct.get(name, 0.0)
        z = value / len(names) + float(rng.normal(0.0, params.item_sd))
        p = 1.0 / (1.0 + math.exp(-z))
        raw = q.min_value + p * (q.max_value - q.min_value)
        raw = q.min_value + round((raw - q.min_value) / q.step) * q.step
        if item in q.reversed_items:
            raw = q.min_value + q.max_value - raw
        out[item] = float(min(q.max_value, max(q.min_value, raw)))
    return out


def _weights(
    q: Questionnaire,
    items: Sequence[str],
    latent: dict[str, float],
    traits: Traits,
    params: ResponseParams,
    rng: np.random.Generator,
) -> dict[str, float]:
    """NASA-TLX weights: the 15 pairwise comparisons, the more demanding one chosen more often."""
    names = list(q.items)
    counts = dict.fromkeys(names, 0)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            za = latent.get(a, 0.0) + traits.construct.get(a, 0.0)
            zb = latent.get(b, 0.0) + traits.construct.get(b, 0.0)
            d = za - zb + float(rng.normal(0.0, params.item_sd))
            counts[a if d > 0 else b] += 1
    return {i: float(counts[i]) for i in items}
