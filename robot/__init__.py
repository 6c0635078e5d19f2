"""The MuJoCo work cell: 7-DOF torque-controlled arm, sanding tool (a `workpieces.Tool`), F/T sensor, controllers, demonstration recording, path validation, rendering, the live robot driver."""

import os

# mujoco picks its GL backend when it is first imported: choose headless EGL before any of
# this package imports mujoco, unless the caller already chose one (e.g. osmesa).
os.environ.setdefault("MUJOCO_GL", "egl")

from robot.arm import IIWA14, TOOL, ArmSpec, ToolSpec, link_masses_kg
from robot.cell import build_cell
from robot.contacts import ContactLog, ContactRecorder, ContactScan, scan_contacts
from robot.controllers import (
    CartesianForceController,
    ForceGains,
    FTSensor,
    HandGains,
    ImpedanceGains,
    gravity_compensation,
    hand_wrench,
    pad_state,
    sensor_contact_force,
)
from robot.demonstration import Demonstration, Stroke, guide_to, record_demonstration
from robot.driver import MODES, DriverContact, RobotDriver, RobotState, Wrench
from robot.errors import RobotError
from robot.ik import IKResult, reach_poses, solve_pose
from robot.mujoco_driver import MujocoDriver
from robot.placement import BasePose, choose_base_pose
from robot.render import render, render_array
from robot.replay import GeomPoses, RobotGeom, geom_poses, robot_geoms
from robot.report import CHECKS, Collision, ExecutionRecord, ValidationReport
from robot.validation import tool_turn_limit_rad_s, validate
from robot.workcell import WorkCell

__all__ = [
    "CHECKS",
    "IIWA14",
    "MODES",
    "TOOL",
    "ArmSpec",
    "BasePose",
    "CartesianForceController",
    "Collision",
    "ContactLog",
    "ContactRecorder",
    "ContactScan",
    "Demonstration",
    "DriverContact",
    "ExecutionRecord",
    "FTSensor",
    "ForceGains",
    "GeomPoses",
    "HandGains",
    "IKResult",
    "ImpedanceGains",
    "MujocoDriver",
    "RobotDriver",
    "RobotError",
    "RobotGeom",
    "RobotState",
    "Stroke",
    "ToolSpec",
    "ValidationReport",
    "WorkCell",
    "Wrench",
    "build_cell",
    "choose_base_pose",
    "geom_poses",
    "gravity_compensation",
    "guide_to",
    "hand_wrench",
    "link_masses_kg",
    "pad_state",
    "reach_poses",
    "record_demonstration",
    "render",
    "render_array",
    "robot_geoms",
    "scan_contacts",
    "sensor_contact_force",
    "solve_pose",
    "tool_turn_limit_rad_s",
    "validate",
]
