"""What a validation run reports: the figures, the contacts that should not happen, the checks.

`ValidationReport.ok` is true when every check of `CHECKS` passes; `failed_checks` names the
ones that did not (in `CHECKS` order), so a caller can tell "the path collides" from "the feed
is too fast" without re-reading the figures, and `failure_reasons` says each in a sentence.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robot.errors import RobotError

__all__ = ["CHECKS", "FEED_KEPT_FRACTION", "Collision", "ExecutionRecord", "ValidationReport"]

#: The joint_speed check also fails when, to keep the joints within their limits, the feed
#: achieved in contact drops below this share of the commanded feed (e.g. --feed 10 m/s).
FEED_KEPT_FRACTION = 0.8

#: The checks `ValidationReport.ok` is made of: name -> what passing means.
CHECKS: dict[str, str] = {
    "reach": "every pose of the path is reachable within the joint limits",
    "collision": "no robot link, sensor, sander or pad edge touches the table or the workpiece",
    "excluded_region": "the pad never touches an excluded region (e.g. the box's protectors)",
    "joint_speed": "no joint moves faster than its datasheet speed limit, and the joints allow at "
    f"least {FEED_KEPT_FRACTION:.0%} of the planned feed in contact (the commanded feed, slower "
    "where the path plans it slower on tight curvature: ToolPath.feed_note)",
}


@dataclass(frozen=True)
class Collision:
    """A contact that should not happen: where, when, between what."""

    kind: str  # "excluded_region" | "robot_environment"
    time_s: float
    pose_index: int  # the path segment being executed (from this pose to the next)
    position: tuple[float, float, float]
    what: str  # e.g. "protectors (part protector_0)" or "link4_geom–table"


@dataclass(frozen=True, eq=False)
class ExecutionRecord:
    """The executed states of a validation run, decimated, for replaying it (the S3 animation).

    Frame i is the state after the control tick at ``time_s[i]``: the model's full ``qpos``
    (the arm joints A1..A7 for the generated cell), the pad's world position and orientation
    (unit quaternion w, x, y, z). float32 (0.3 µm at the pad for a 1.3 m arm). Memory is
    bounded: about 20-30 frames per simulated second, never more than ``MAX_FRAMES`` frames
    (a longer run is decimated more), (nq + 8) x 4 bytes a frame: at most ~1.2 MB.
    ``model`` is the cell's compiled MjModel (shared with the cell, not copied), so the arm
    can be redrawn from ``qpos`` with forward kinematics (`robot.replay.geom_poses`).
    """

    #: the most frames a record holds, whatever the run's length
    MAX_FRAMES = 20_000

    time_s: NDArray[np.float32]  # (m,) simulated time of each frame
    qpos: NDArray[np.float32]  # (m, nq) the model's joint positions
    pad_position: NDArray[np.float32]  # (m, 3) world, metres
    pad_wxyz: NDArray[np.float32]  # (m, 4) world orientation of the pad site
    rate_hz: float  # frames per simulated second (1 / the frame period)
    model: Any = field(default=None, repr=False)  # mujoco.MjModel of the cell

    def __len__(self) -> int:
        return len(self.time_s)

    def decimated(self, max_frames: int) -> ExecutionRecord:
        """The record at `even_frames` of its frames (itself when it has no more than
        ``max_frames``); ``rate_hz`` becomes the kept frames' mean rate."""
        keep = even_frames(len(self), max_frames)
        n, m = len(self), len(keep)
        if m == n:
            return self
        return replace(
            self,
            time_s=self.time_s[keep],
            qpos=self.qpos[keep],
            pad_position=self.pad_position[keep],
            pad_wxyz=self.pad_wxyz[keep],
            rate_hz=self.rate_hz * (m - 1) / (n - 1) if m > 1 else self.rate_hz,
        )


def even_frames(n: int, max_frames: int) -> NDArray[np.int64]:
    """Indices of at most ``max_frames`` evenly spaced frames of ``n`` (all when n is no more),
    the first and (for ``max_frames`` >= 2) the last kept: what a replay draws of a long run."""
    if max_frames < 1:
        raise RobotError(f"max_frames must be >= 1; got {max_frames!r}")
    if n <= max_frames:
        return np.arange(n, dtype=np.int64)
    return np.unique(np.linspace(0, n - 1, max_frames).round().astype(np.int64))


@dataclass(frozen=True)
class ValidationReport:
    """What executing a ToolPath in simulation showed. Units: m, N, s, m²."""

    workpiece: str
    target: str
    tool: str  # the workpieces.TOOLS name of the tool on the flange
    n_poses: int
    reachable: bool
    unreachable_indices: tuple[int, ...]
    unreachable_positions: tuple[tuple[float, float, float], ...]
    ik_position_error_max_m: float
    tracking_error_mean_m: float
    tracking_error_max_m: float
    force_commanded_n: float
    force_mean_n: float
    force_min_n: float
    force_max_n: float
    force_mean_contact_solver_n: float
    contact_fraction: float
    excluded_contact: bool
    collision: bool
    collisions: tuple[Collision, ...]
    n_collision_steps: int
    joint_speed_max_fraction: float  # max over time and joints of |q̇| / datasheet speed limit
    joint_speed_worst_joint: int  # the arm joint (1..7, A1..A7) where that maximum occurred
    coverage: float
    off_target_area_m2: float
    feed_m_s: float
    path_length_m: float
    sim_time_s: float
    wall_time_s: float
    # When and where the joint-speed maximum occurred: time in the run, the path segment
    # (from this pose to the next; -1 unknown) and its move kind ("pass", "lift", ...).
    joint_speed_worst_time_s: float = float("nan")
    joint_speed_worst_pose: int = -1
    joint_speed_worst_move: str = ""
    # The reference is slowed where a joint would exceed joint_speed_limit_fraction of its
    # datasheet speed (or change speed too abruptly): the feed achieved on the in-contact
    # segments (their length over their time) and how many segments were slowed.
    joint_speed_limit_fraction: float = float("nan")  # NaN: timing from the feed alone
    feed_achieved_m_s: float = float("nan")
    slowed_segments: int = 0
    # The in-contact feed the path planned (`feed_m_s` where the path plans no slower feed;
    # NaN: unknown, then `feed_m_s` counts) and the path's word on why it is lower.
    feed_planned_m_s: float = float("nan")
    feed_note: str = ""
    # The executed states (decimated; see ExecutionRecord), None when not recorded. Not part
    # of equality, hashing or to_dict (a replay, not a figure).
    execution: ExecutionRecord | None = field(default=None, compare=False, repr=False)

    @property
    def planned_feed(self) -> float:
        """The in-contact feed the run is held to: `feed_planned_m_s`, else `feed_m_s`."""
        p = self.feed_planned_m_s
        return float(p) if math.isfinite(p) else self.feed_m_s

    @property
    def feed_reduced(self) -> bool:
        """The in-contact feed achieved is more than 1 % below the planned feed."""
        return bool(self.feed_achieved_m_s < 0.99 * self.planned_feed)

    @property
    def failed_checks(self) -> tuple[str, ...]:
        """Names (keys of `CHECKS`, in that order) of the checks that failed; () when ok."""
        failed = {
            "reach": not self.reachable,
            "collision": self.collision,
            "excluded_region": self.excluded_contact,
            "joint_speed": not self.joint_speed_max_fraction <= 1.0  # NaN fails too
            or self.feed_achieved_m_s < FEED_KEPT_FRACTION * self.planned_feed,
        }
        return tuple(name for name in CHECKS if failed[name])

    @property
    def ok(self) -> bool:
        """Reachable, no collision, no excluded contact, joint speeds within the datasheet's."""
        return not self.failed_checks

    @property
    def failure_reasons(self) -> tuple[str, ...]:
        """One sentence per failed check: what happened and what to change."""
        out = []
        for name in self.failed_checks:
            if name == "reach":
                idx = self.unreachable_indices
                out.append(
                    f"reach: {len(idx)} of {self.n_poses} poses are out of the arm's reach "
                    f"(first at pose {idx[0]}, {list(self.unreachable_positions[0])}); choose "
                    "another region, move the workpiece or use the linear track"
                    if idx
                    else "reach: a pose is out of the arm's reach"
                )
            elif name == "collision":
                first = next((c for c in self.collisions if c.kind == "robot_environment"), None)
                where = f" (first: {first.what} at t = {first.time_s:.2f} s)" if first else ""
                out.append(
                    f"collision: the robot touched the table or workpiece in "
                    f"{self.n_collision_steps} recorded steps{where}"
                )
            elif name == "excluded_region":
                first = next((c for c in self.collisions if c.kind == "excluded_region"), None)
                where = f": {first.what} at pose {first.pose_index}" if first else ""
                out.append(f"excluded_region: the pad touched an excluded region{where}")
            else:
                when = (
                    f" at t = {self.joint_speed_worst_time_s:.2f} s (pose {self.joint_speed_worst_pose}, "
                    f"{self.joint_speed_worst_move or 'unknown'} move)"
                    if math.isfinite(self.joint_speed_worst_time_s)
                    else ""
                )
                if not self.joint_speed_max_fraction > 1.0 and self.feed_achieved_m_s < (
                    FEED_KEPT_FRACTION * self.planned_feed
                ):
                    planned = (
                        f"the planned {self.planned_feed:.3g} m/s (commanded {self.feed_m_s:g} m/s)"
                        if self.planned_feed < 0.999 * self.feed_m_s
                        else f"the commanded {self.feed_m_s:g} m/s"
                    )
                    out.append(
                        f"joint_speed: to keep the joints within {self.joint_speed_limit_fraction:g} "
                        f"of their datasheet speeds the feed in contact drops to "
                        f"{self.feed_achieved_m_s:.3g} m/s of {planned} "
                        f"({self.slowed_segments} segments slowed); lower the feed"
                    )
                    continue
                at = (
                    f"the planned feed {self.planned_feed:.3g} m/s (commanded {self.feed_m_s:g} m/s)"
                    if self.planned_feed < 0.999 * self.feed_m_s
                    else f"the feed {self.feed_m_s:g} m/s"
                )
                out.append(
                    f"joint_speed: joint A{self.joint_speed_worst_joint} moved "
                    f"{self.joint_speed_max_fraction:.2f} x its datasheet speed limit{when} at "
                    f"{at}; lower the feed"
                )
        return tuple(out)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (lists, floats, ints, strings, bools; NaN as None), with ``ok``,
        ``failed_checks`` and ``failure_reasons``; without the ``execution`` record."""

        def clean(v: Any) -> Any:
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            if isinstance(v, list | tuple):
                return [clean(x) for x in v]
            if isinstance(v, bool | np.bool_):
                return bool(v)
            if isinstance(v, int | np.integer):
                return int(v)
            if isinstance(v, float | np.floating):
                return None if not math.isfinite(float(v)) else float(v)
            return v

        out = clean(asdict(replace(self, execution=None)))
        out.pop("execution", None)
        out["ok"] = self.ok
        out["failed_checks"] = list(self.failed_checks)
        out["failure_reasons"] = list(self.failure_reasons)
        out["feed_reduced"] = self.feed_reduced
        out["planned_feed"] = self.planned_feed
        return out
