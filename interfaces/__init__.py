"""The study conditions, the task model and the participant interface shared by every front-end (simulated, tablet, projector, HMD)."""

from typing import Any

from interfaces.conditions import (
    CONDITIONS,
    Condition,
    ConditionError,
    condition_names,
    get_condition,
    register_condition,
)
from interfaces.participant import (
    HMD_FOV_DEG,
    STEPS,
    ClearContacts,
    ContactInput,
    Done,
    Participant,
    UndoContacts,
    UndoCrop,
    View,
    build_view,
    display_camera,
    look_at_camera,
)
from interfaces.task import STAGES, CropEdit, TaskConfig, TaskError, TaskModel

__all__ = [
    "CONDITIONS",
    "HMD_FOV_DEG",
    "STAGES",
    "STEPS",
    "ClearContacts",
    "Condition",
    "ConditionError",
    "ContactInput",
    "CropEdit",
    "Done",
    "Participant",
    "PipelineResult",
    "PipelineSummary",
    "TaskConfig",
    "TaskError",
    "TaskModel",
    "UndoContacts",
    "UndoCrop",
    "View",
    "build_view",
    "condition_names",
    "display_camera",
    "get_condition",
    "look_at_camera",
    "register_condition",
    "run_pipeline",
]


def __getattr__(name: str) -> Any:
    # The pipeline needs the MuJoCo cell; import it only when asked for, so front-ends that
    # only hold a TaskModel do not load MuJoCo.
    if name in ("run_pipeline", "PipelineResult", "PipelineSummary"):
        from interfaces import pipeline

        return getattr(pipeline, name)
    raise AttributeError(f"module 'interfaces' has no attribute {name!r}")
