"""A simulated person: what stays the same across their sessions, and sampled demographics.

Seeds come from names, never from the order of execution: `derive_seed(master, "P03")` for a
participant, `derive_seed(master, "P03", "T-T")` for one of their sessions, so a resumed run or
another number of workers draws exactly the same numbers.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from study.simulated.params import SimulationParams
from workpieces import as_rng

__all__ = ["CONSTRUCTS", "Traits", "derive_seed", "sample_demographics"]

#: the latent constructs of the response model (study.simulated.responses)
CONSTRUCTS = (
    "mental",
    "physical",
    "temporal",
    "performance",
    "effort",
    "frustration",
    "understanding",
    "workload_low",
    "goal",
    "learnability",
    "familiarity",
    "error_free",
    "attractiveness",
    "perspicuity",
    "efficiency",
    "dependability",
    "stimulation",
    "novelty",
)


def derive_seed(master: int, *names: str) -> int:
    """A 63-bit seed from the master seed and names (SHA-256: stable across processes)."""
    text = "\x1f".join([str(int(master)), *map(str, names)])
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "big") >> 1


@dataclass(frozen=True)
class Traits:
    """A participant's own constants: tendencies of the answers, strength and speed."""

    general: float
    """General tendency to answer positively (logit units)."""
    construct: dict[str, float] = field(default_factory=dict)
    """Per-construct tendency (logit units)."""
    speed_factor: float = 1.0
    """Multiplies every action time."""
    press_force_n: float = 10.0
    stroke_speed_m_s: float = 0.05

    @classmethod
    def sample(cls, params: SimulationParams, seed: int) -> Traits:
        rng = as_rng(seed)
        r, b, t = params.responses, params.behaviour, params.timing
        general = float(rng.normal(0.0, r.participant_sd))
        construct = {c: float(rng.normal(0.0, r.trait_sd)) for c in CONSTRUCTS}
        speed = float(np.exp(rng.normal(0.0, t.speed_sd)))
        force = float(np.clip(rng.normal(b.press_force_n, b.press_force_sd_n), 4.0, 40.0))
        vel = float(np.clip(rng.normal(b.stroke_speed_m_s, b.stroke_speed_sd), 0.02, 0.12))
        return cls(general, construct, speed, force, vel)


def sample_demographics(seed: int) -> dict[str, Any]:
    """Demographics like the paper's samples (age about 25 +- 3, mostly male, some
    proficient in robotics, none with sanding experience)."""
    rng = as_rng(seed)
    return {
        "age": int(np.clip(round(rng.normal(25.2, 3.2)), 19, 35)),
        "gender": "female" if rng.random() < 0.18 else "male",
        "robotics_experience": "proficient" if rng.random() < 0.38 else "none",
        "sanding_experience": "none",
    }
