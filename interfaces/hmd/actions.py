"""What the HMD's requests become for the session: picks, crops, steps, hand-guiding; and
which requests a view's condition and stage accept."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from interfaces.task import CropEdit

__all__ = [
    "CROP_TYPES",
    "PICK_TYPES",
    "Action",
    "CropAction",
    "GuideAction",
    "PickAction",
    "StepAction",
    "accepted_inputs",
    "step_commands",
]

PICK_TYPES = ("pick_ray", "pick_points")
CROP_TYPES = ("crop_box", "crop_rect")


@dataclass(frozen=True, eq=False)
class PickAction:
    """Contact points picked in the HMD: ``points`` (k, 3) world, metres; ``cloud_indices``
    (k,) their indices in the view's object_points (-1 for points given directly)."""

    points: NDArray[np.float64]
    cloud_indices: NDArray[np.int64]
    source: str = "hmd"


@dataclass(frozen=True, eq=False)
class CropAction:
    """A surface edit (box or screen rectangle with the HMD's camera)."""

    edit: CropEdit


@dataclass(frozen=True)
class StepAction:
    """``next`` (end the step), ``undo`` (the last input), ``clear`` (every input of the step);
    in S3 with the HMD as the display ``approve`` / ``reject`` (the validated path)."""

    command: str


@dataclass(frozen=True, eq=False)
class GuideAction:
    """Hand-guiding input for the robot conditions: the hand's pad ``target`` (world, m; a
    picked cloud point when the client sent a ray, ``cloud_index`` then >= 0) and the press
    (N), or ``release`` (lift off and let go)."""

    target: NDArray[np.float64] | None
    press_force_n: float
    release: bool
    cloud_index: int = -1


Action = PickAction | CropAction | StepAction | GuideAction


def accepted_inputs(view: Any) -> tuple[str, ...]:
    """Client message types the view's condition and stage allow (``step`` always): picking
    in the contacts stage when the condition's input device is the HMD, cropping in the edit
    stage when the condition has editing, hand-guiding (``guide``) in the contacts stage when
    the input device is the robot. A view without a condition allows every input of its
    stage."""
    cond = getattr(view, "condition", None)
    stage = getattr(view, "stage", None)
    out = ["step"]
    if stage == "contacts" and (cond is None or cond.input_device == "hmd"):
        out += PICK_TYPES
    if stage == "contacts" and (cond is None or cond.input_device == "robot"):
        out.append("guide")
    if stage == "edit" and (cond is None or cond.edit_and_validate):
        out += CROP_TYPES
    return tuple(out)


def step_commands(view: Any) -> tuple[str, ...]:
    """``step`` commands the view allows: next, undo, clear always (the session decides what
    they do in its step); approve and reject only in the plan_validate stage of a condition
    whose feedback display is the HMD (elsewhere the tablet approves). A view without a
    condition allows them in plan_validate."""
    cond = getattr(view, "condition", None)
    out = ["next", "undo", "clear"]
    if getattr(view, "stage", None) == "plan_validate" and (
        cond is None or cond.feedback_display == "hmd"
    ):
        out += ["approve", "reject"]
    return tuple(out)
