"""The robot as a live session sees it: state, flange wrench, modes, hand-guiding, contacts,
execution — the `RobotDriver` interface and the types it returns.

The simulated cell implements it in `robot.mujoco_driver` (`MujocoDriver`); docs/ROBOT_DRIVER.md
says how a real arm implements it through ROS 2 ros2_control.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robot.report import ValidationReport

if TYPE_CHECKING:  # pragma: no cover - annotations only
    from planning import ToolPath

__all__ = ["MODES", "DriverContact", "RobotDriver", "RobotState", "Wrench"]

#: the driver modes: the arm floats / a hand guides the floating arm / the arm holds its pose
MODES: tuple[str, ...] = ("gravity_compensation", "hand_guiding", "hold")


@dataclass(frozen=True)
class RobotState:
    """Joint positions (rad; a linear track first, m) and velocities, flange and TCP pose
    (world frame, m; rotations 3x3 with the tool axis as third column), time (s, driver clock)."""

    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    flange_position: NDArray[np.float64]
    flange_rotation: NDArray[np.float64]
    tcp_position: NDArray[np.float64]
    tcp_rotation: NDArray[np.float64]
    time_s: float
    mode: str
    link_positions: NDArray[np.float64]
    """(L, 3) world positions of the arm's joints from the base to the flange, then the TCP:
    the polyline a front-end draws the arm as."""


@dataclass(frozen=True)
class Wrench:
    """External wrench on the tool, tool (sensor) frame, tool load removed: force (N), torque
    about the sensor's measuring point (N m). ``*_world``: the same in the world frame."""

    force_n: NDArray[np.float64]
    torque_nm: NDArray[np.float64]
    force_world_n: NDArray[np.float64]
    torque_world_nm: NDArray[np.float64]


@dataclass(frozen=True)
class DriverContact:
    """One contact sample: pad centre (world, m), sensor force along the surface normal (N),
    the outward surface normal used, driver time (s)."""

    point: NDArray[np.float64]
    force_n: float
    normal: NDArray[np.float64]
    time_s: float


@runtime_checkable
class RobotDriver(Protocol):
    """What a live session needs from a robot, simulated or real."""

    def state(self) -> RobotState: ...

    def wrench(self) -> Wrench: ...

    def set_mode(self, mode: str) -> None: ...

    def guide(
        self,
        target: ArrayLike | None = None,
        *,
        normal: ArrayLike | None = None,
        press_force_n: float = 0.0,
        force: ArrayLike | None = None,
    ) -> None: ...

    def on_contact(self, callback: Callable[[DriverContact], None]) -> None: ...

    def contacts(self) -> list[DriverContact]: ...

    def execute(
        self, path: ToolPath, *, validation: ValidationReport | None = None, force_n: float = 10.0
    ) -> ValidationReport: ...
