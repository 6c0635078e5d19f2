"""Questionnaire pages for the browser: what a page shows and what a complete submit is.

The page description (`page_spec`) comes from the analysis package's questionnaire definition
(`analysis.questionnaires`: items, labels, scale), so the browser asks exactly the items the
analysis scores, in the definition's order:

- NASA-TLX (`tlx`): one slider per subscale, 0-100 in steps of 5, no numbers shown, anchored
  "very low" / "very high" (performance: "perfect" / "failure"); a slider counts as answered
  only once the participant moved or clicked it;
- the TLX weights (kind ``weights``): the 15 pairwise comparisons of the six subscales, the
  answer is how often each subscale was chosen (0-5, sum 15);
- UEQ: the 26 semantic differentials, left term / right term as in the definition's labels
  (the standard order and orientation, item 1 "annoying / enjoyable"), seven circles between;
- every other rating questionnaire (QUESI, model understanding): its scale min..max as circles
  with the end points anchored.

`check_answers` refuses an incomplete or out-of-scale submit with a message naming what is
missing; the page shows it and keeps the participant's entries.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["AnswerError", "check_answers", "page_spec", "pair_key"]

TLX_ANCHORS = {"performance": ("Perfect", "Failure")}


class AnswerError(ValueError):
    """A questionnaire submit that is incomplete or off the scale."""


def pair_key(a: str, b: str) -> str:
    return f"{a}|{b}"


def page_spec(name: str, items: Sequence[str] | None = None) -> dict[str, Any]:
    """The JSON-safe description of one questionnaire page (see the module docstring)."""
    from analysis.questionnaires import builtin_registry

    q = builtin_registry().get(name)
    order = list(items) if items is not None else list(q.items)
    unknown = [i for i in order if i not in q.items]
    if unknown:
        raise AnswerError(f"questionnaire {name!r} has no items {unknown}; items: {list(q.items)}")
    labels = dict(zip(q.items, q.item_labels or q.items, strict=True))
    spec: dict[str, Any] = {
        "name": q.name,
        "title": q.title,
        "min": q.min_value,
        "max": q.max_value,
        "step": q.step,
    }
    if q.kind == "weights":
        spec["kind"] = "pairs"
        spec["items"] = [{"name": i, "label": _tlx_label(i)} for i in order]
        spec["pairs"] = [list(p) for p in itertools.combinations(order, 2)]
        spec["instructions"] = (
            "For each pair, choose the one that contributed more to the workload."
        )
        return spec
    if q.name == "tlx":
        spec["kind"] = "slider"
        spec["items"] = [
            {"name": i, "label": labels[i], "left": a, "right": b}
            for i in order
            for a, b in [TLX_ANCHORS.get(i, ("Very low", "Very high"))]
        ]
        spec["instructions"] = "Mark each scale; there are no numbers."
        return spec
    if all(" / " in labels[i] for i in order):
        spec["kind"] = "differential"
        spec["items"] = [
            {"name": i, "label": labels[i], "left": left, "right": right}
            for i in order
            for left, right in [labels[i].split(" / ", 1)]
        ]
        spec["instructions"] = "Choose the circle that best matches your impression."
        return spec
    spec["kind"] = "rating"
    spec["items"] = [
        {"name": i, "label": labels[i], "left": "Fully disagree", "right": "Fully agree"}
        for i in order
    ]
    spec["instructions"] = "How much do you agree?"
    return spec


def _tlx_label(item: str) -> str:
    from analysis.questionnaires import builtin_registry

    tlx = builtin_registry().get("tlx")
    return dict(zip(tlx.items, tlx.item_labels or tlx.items, strict=True)).get(item, item)


def check_answers(spec: Mapping[str, Any], answers: Any) -> dict[str, float]:
    """The answers of a submitted page as item -> value; AnswerError when incomplete or invalid."""
    if not isinstance(answers, Mapping):
        raise AnswerError(
            f"answers must be an object of item -> value; got {type(answers).__name__}"
        )
    if spec["kind"] == "pairs":
        chosen: dict[str, float] = {i["name"]: 0.0 for i in spec["items"]}
        missing = []
        for a, b in spec["pairs"]:
            pick = answers.get(pair_key(a, b))
            if pick not in (a, b):
                missing.append(f"{a} vs {b}")
                continue
            chosen[pick] += 1.0
        if missing:
            raise AnswerError(f"{len(missing)} comparison(s) unanswered: {', '.join(missing)}")
        return chosen
    out: dict[str, float] = {}
    missing = []
    bad = []
    lo, hi, step = float(spec["min"]), float(spec["max"]), float(spec["step"])
    for item in spec["items"]:
        value = answers.get(item["name"])
        if value is None or value == "":
            missing.append(item["label"])
            continue
        try:
            v = float(value)
        except (TypeError, ValueError):
            bad.append(f"{item['label']}={value!r}")
            continue
        k = (v - lo) / step if step else 0.0
        if not (lo <= v <= hi) or not math.isclose(k, round(k), abs_tol=1e-9):
            bad.append(f"{item['label']}={value!r}")
            continue
        out[item["name"]] = v
    if missing or bad:
        parts = []
        if missing:
            parts.append(f"{len(missing)} unanswered: {', '.join(missing)}")
        if bad:
            parts.append(f"off the scale {lo:g}..{hi:g} step {step:g}: {', '.join(bad)}")
        raise AnswerError("; ".join(parts))
    return out
