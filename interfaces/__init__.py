"""The study conditions and the task model shared by every front-end (simulated, tablet, projector, HMD)."""

from typing import Any

from interfaces.conditions import (
    CONDITIONS,
    Condition,
    ConditionError,
    condition_names,
    get_condition,
    register_condition,
)
from interfaces.task import STAGES, CropEdit, TaskConfig, TaskError, TaskModel

__all__ = [
    "CONDITIONS",
    "STAGES",
    "Condition",
    "ConditionError",
    "CropEdit",
    "PipelineResult",
    "PipelineSummary",
    "TaskConfig",
    "TaskError",
    "TaskModel",
    "condition_names",
    "get_condition",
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
