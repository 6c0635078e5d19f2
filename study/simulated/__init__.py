"""Simulated participants: behaviour, time and response models acting on the real task core.

Simulated data are for piloting a protocol and planning power, not evidence.
"""

from study.simulated.behaviour import SimulatedParticipant, target_samples
from study.simulated.params import (
    BehaviourParams,
    ResponseParams,
    SimulationParams,
    SimulationParamsError,
    TimingParams,
)
from study.simulated.responses import Experience, answer_questionnaire, constructs
from study.simulated.traits import CONSTRUCTS, Traits, derive_seed, sample_demographics

__all__ = [
    "CONSTRUCTS",
    "BehaviourParams",
    "Experience",
    "ResponseParams",
    "SimulatedParticipant",
    "SimulationParams",
    "SimulationParamsError",
    "TimingParams",
    "Traits",
    "answer_questionnaire",
    "constructs",
    "derive_seed",
    "sample_demographics",
    "target_samples",
]
