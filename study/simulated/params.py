"""Parameters of the simulated participants: behaviour, time model and response model.

One frozen dataclass per group; `SimulationParams.from_mapping` reads a protocol's
``simulation:`` block (``behaviour:``, ``timing:``, ``responses:`` sub-mappings, every key
optional) and names the key path of anything wrong. The defaults and their meaning are in
docs/SIMULATION.md.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "BehaviourParams",
    "ResponseParams",
    "SimulationParams",
    "SimulationParamsError",
    "TimingParams",
]


class SimulationParamsError(ValueError):
    """A ``simulation.<key>`` of a protocol is unknown or out of range."""


@dataclass(frozen=True)
class BehaviourParams:
    """How a simulated participant gives contacts, judges feedback, edits and approves."""

    planned_strokes: int = 3
    """Strokes a participant plans to demonstrate on the robot before looking."""
    max_strokes: int = 7
    planned_taps: int = 6
    """Points a participant plans to tap on a tablet or in the HMD before looking."""
    max_taps: int = 14
    satisfied_iou: float = 0.85
    """Perceived match of highlighted inliers and intent at which the participant stops."""
    perception_sd: float = 0.04
    """Noise of the perceived match (on an HMD: times `hmd_perception_factor`)."""
    hmd_perception_factor: float = 2.0
    discrete_extra_rounds: int = 1
    """With discrete feedback: how many times the participant adds input after a look."""
    press_force_n: float = 10.0
    press_force_sd_n: float = 2.0
    """Between-participant SD of the press force (each person presses their own way)."""
    stroke_speed_m_s: float = 0.05
    stroke_speed_sd: float = 0.01
    tablet_tap_sd_px: float = 6.0
    """Screen-space SD of a finger tap on the tablet (pixels of a 640-px-wide view)."""
    tablet_pick_radius_px: float = 15.0
    hmd_tap_sd_deg: float = 1.2
    """Angular SD of an HMD air tap (hand ray), degrees."""
    hmd_pick_radius_deg: float = 2.5
    edit_sd_px: float = 8.0
    """Imprecision of a drawn rectangle's edges, pixels."""
    edit_margin_px: float = 6.0
    """How far a participant keeps a rectangle edge away from the intended area."""
    retry_margin_px: float = 15.0
    """Extra margin after a failed validation (crop more conservatively)."""
    max_edits: int = 8
    touched_radius_m: float = 0.06
    """After a failed validation: the surface within this distance of where the replay showed
    the pad on an excluded region is boxed (about the pad's radius)."""
    max_looks: int = 4
    """In the HMD: how many parts of the surface a person turns to, per edit, for one to box."""
    max_retries: int = 3
    """After a failed validation, how many times a participant edits again and re-validates
    before deploying what there is (a careful participant does not deploy a path the replay
    showed on a protector after one try; the runner allows at most 3 retries)."""
    min_off_target_fraction: float = 0.02
    """Stop editing when less than this fraction of the surface looks off the intent ..."""
    min_spare_vertices: int = 10
    """... and fewer vertices than this lie on an excluded region (the box's protectors)."""


@dataclass(frozen=True)
class TimingParams:
    """Seconds per action; a participant's own speed scales all of them (lognormal)."""

    intro_s: float = 60.0
    grab_robot_s: float = 4.0
    """Per stroke: take the handle, bring the pad to the start of the stroke."""
    tablet_tap_s: float = 2.5
    hmd_tap_s: float = 4.0
    head_turn_s: float = 1.5
    step_back_s: float = 2.0
    """In the HMD: stepping back to see the whole surface, per unit of the distance ratio."""
    missed_tap_s: float = 2.0
    look_s: float = 3.0
    """Looking at a feedback update."""
    discrete_look_s: float = 8.0
    edit_s: float = 7.0
    validate_look_s: float = 6.0
    approve_s: float = 2.0
    speed_sd: float = 0.2
    """SD of log(participant speed factor)."""
    practice: float = 0.05
    """Time saved per previous session (fraction), a practice effect by position."""


def _default_coefficients() -> dict[str, float]:
    return {
        # NASA-TLX constructs (higher = more workload)
        "mental_base": -0.7,
        "mental_hmd": 1.1,
        "mental_tablet": 0.0,
        "mental_per_update": 0.02,
        "mental_overlay": 0.3,
        "mental_head_turn": 0.05,
        "mental_robot_feedback": 0.5,
        "physical_base": -1.8,
        "physical_work": 1.5,
        "physical_hmd_tap": 0.04,
        "temporal_base": -1.2,
        "temporal_per_min": 0.2,
        "effort_base": -0.8,
        "effort_per_input": 0.03,
        "effort_hmd": 0.5,
        "effort_work": 0.5,
        "frustration_base": -1.6,
        "frustration_hmd": 1.0,
        "frustration_per_retry": 0.6,
        "frustration_per_miss": 0.15,
        "frustration_error": 1.0,
        "frustration_unachieved": 1.0,
        "performance_base": 0.8,
        "performance_achieved": -2.2,
        "performance_retry": 0.4,
        "performance_error": 0.8,
        # model understanding
        "understanding_base": -1.4,
        "understanding_feedback": 2.4,
        "understanding_continuous": 0.35,
        "understanding_overlay": 0.3,
        "understanding_per_update": 0.02,
        "understanding_achieved": 0.5,
        # QUESI constructs (higher = more intuitive)
        "intuitive_per_min": 0.05,
        "goal_achieved": 2.5,
        "goal_retry": 0.4,
        "goal_error": 1.0,
        "learn_hmd": -0.7,
        "learn_tablet": 0.5,
        "learn_understanding": 0.2,
        "familiar_tablet": 1.2,
        "familiar_robot": 0.1,
        "familiar_hmd": -0.5,
        # UEQ constructs
        "efficiency_per_min": -0.3,
        "stimulation_hmd": 0.8,
        "stimulation_robot": 0.3,
        "novelty_hmd": 1.2,
        "novelty_tablet": -0.3,
    }


@dataclass(frozen=True)
class ResponseParams:
    """The latent answer model: coefficients, random effects and item noise (logit units)."""

    participant_sd: float = 0.5
    """SD of a participant's general tendency (same in every condition)."""
    trait_sd: float = 0.3
    """SD of a participant's tendency per construct (workload, understanding, ...)."""
    item_sd: float = 0.5
    """SD of the noise of one answer."""
    session_sd: float = 0.25
    """SD of the day-form of one session (shared by all items of that session)."""
    reference_work_nm: float = 30.0
    """Demonstration work (N x m pressed along the strokes) that counts as one unit."""
    coefficients: dict[str, float] = field(default_factory=_default_coefficients)


def _check_group(cls: type, data: Any, where: str) -> Any:
    if data is None:
        return cls()
    if not isinstance(data, Mapping):
        raise SimulationParamsError(
            f"{where} must be a mapping of parameters; got {type(data).__name__}"
        )
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise SimulationParamsError(
            f"{where}.{unknown[0]} is not a parameter; accepted: {', '.join(fields)}"
        )
    values: dict[str, Any] = {}
    defaults = cls()
    for key, raw in data.items():
        default = getattr(defaults, key)
        path = f"{where}.{key}"
        if isinstance(default, dict):
            if not isinstance(raw, Mapping):
                raise SimulationParamsError(f"{path} must be a mapping; got {raw!r}")
            bad = sorted(set(raw) - set(default))
            if bad:
                raise SimulationParamsError(
                    f"{path}.{bad[0]} is not a coefficient; accepted: {', '.join(default)}"
                )
            merged = dict(default)
            for k, v in raw.items():
                merged[k] = _number(v, f"{path}.{k}", allow_negative=True)
            values[key] = merged
            continue
        if isinstance(default, int) and not isinstance(default, bool):
            if isinstance(raw, bool) or not isinstance(raw, int) or raw < 0:
                raise SimulationParamsError(f"{path} must be a non-negative integer; got {raw!r}")
            values[key] = raw
        else:
            values[key] = _number(raw, path, allow_negative=False)
    out = cls(**values)
    _check_relations(out, where)
    return out


def _number(raw: Any, path: str, *, allow_negative: bool) -> float:
    if isinstance(raw, bool) or not isinstance(raw, int | float) or not math.isfinite(raw):
        raise SimulationParamsError(f"{path} must be a finite number; got {raw!r}")
    if not allow_negative and raw < 0:
        raise SimulationParamsError(f"{path} must be >= 0; got {raw!r}")
    return float(raw)


def _check_relations(p: Any, where: str) -> None:
    if isinstance(p, BehaviourParams):
        if p.planned_strokes < 1 or p.max_strokes < p.planned_strokes:
            raise SimulationParamsError(
                f"{where}.max_strokes must be >= planned_strokes >= 1; got "
                f"{p.max_strokes} and {p.planned_strokes}"
            )
        if p.planned_taps < 1 or p.max_taps < p.planned_taps:
            raise SimulationParamsError(
                f"{where}.max_taps must be >= planned_taps >= 1; got {p.max_taps} and "
                f"{p.planned_taps}"
            )
        if not 0 < p.satisfied_iou <= 1:
            raise SimulationParamsError(
                f"{where}.satisfied_iou must be in (0, 1]; got {p.satisfied_iou}"
            )
        if p.press_force_n <= 3.0:
            raise SimulationParamsError(
                f"{where}.press_force_n must exceed the 3 N contact threshold; got "
                f"{p.press_force_n}"
            )
        if p.stroke_speed_m_s <= 0:
            raise SimulationParamsError(
                f"{where}.stroke_speed_m_s must be > 0; got {p.stroke_speed_m_s}"
            )
    if isinstance(p, TimingParams) and p.practice >= 0.2:
        raise SimulationParamsError(f"{where}.practice must be < 0.2; got {p.practice}")


@dataclass(frozen=True)
class SimulationParams:
    """Everything the simulated participants need, from the protocol's ``simulation:``."""

    behaviour: BehaviourParams = field(default_factory=BehaviourParams)
    timing: TimingParams = field(default_factory=TimingParams)
    responses: ResponseParams = field(default_factory=ResponseParams)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None) -> SimulationParams:
        """Parse a protocol's ``simulation:`` block; errors name ``simulation.<key>``."""
        if data is None:
            return cls()
        if not isinstance(data, Mapping):
            raise SimulationParamsError(
                f"simulation must be a mapping with behaviour/timing/responses; got "
                f"{type(data).__name__}"
            )
        groups = {"behaviour": BehaviourParams, "timing": TimingParams, "responses": ResponseParams}
        unknown = sorted(set(data) - set(groups))
        if unknown:
            raise SimulationParamsError(
                f"simulation.{unknown[0]} is not a parameter group; accepted: {', '.join(groups)}"
            )
        return cls(
            **{
                name: _check_group(group, data.get(name), f"simulation.{name}")
                for name, group in groups.items()
            }
        )
