"""The HMD bridge: a versioned JSON-over-WebSocket protocol for a head-mounted client, its
server (served next to the session), a reference Python client and an HMD emulator page."""

from interfaces.hmd.actions import (
    Action,
    CropAction,
    GuideAction,
    PickAction,
    StepAction,
    accepted_inputs,
)
from interfaces.hmd.client import HmdClient
from interfaces.hmd.picking import RayPick, pick_on_ray
from interfaces.hmd.protocol import (
    CLIENT_TYPES,
    ERROR_CODES,
    PROTOCOL,
    SERVER_TYPES,
    VERSION,
    HmdProtocolError,
    parse_client_message,
)
from interfaces.hmd.robot_link import RobotLink
from interfaces.hmd.server import HMD_FOV_DEG, HmdServer

__all__ = [
    "CLIENT_TYPES",
    "ERROR_CODES",
    "HMD_FOV_DEG",
    "PROTOCOL",
    "SERVER_TYPES",
    "VERSION",
    "Action",
    "CropAction",
    "GuideAction",
    "HmdClient",
    "HmdProtocolError",
    "HmdServer",
    "PickAction",
    "RayPick",
    "RobotLink",
    "StepAction",
    "accepted_inputs",
    "parse_client_message",
    "pick_on_ray",
]
