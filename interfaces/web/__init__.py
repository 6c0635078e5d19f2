"""Real sessions in the browser: the tablet app, the projector view, questionnaires, the console.

`WebServer` is the authenticated front (viser behind it on 127.0.0.1); `BrowserParticipant`
implements `interfaces.Participant` for a person at the tablet; `SessionConsole` is the
experimenter's page; `LiveRobot` hand-guides the simulated robot from the page. Design and security: docs/WEB.md.
"""

from interfaces.web.auth import Tokens, new_token
from interfaces.web.participant import BrowserParticipant, SessionAborted
from interfaces.web.projector import ProjectorConfig, world_to_projector_pixels
from interfaces.web.questionnaires import AnswerError, check_answers, page_spec
from interfaces.web.robot_input import LiveRobot
from interfaces.web.scene import client_camera, downsample_indices, pick_point, pixel_ray
from interfaces.web.server import WebServer

__all__ = [
    "AnswerError",
    "BrowserParticipant",
    "LiveRobot",
    "ProjectorConfig",
    "SessionAborted",
    "Tokens",
    "WebServer",
    "check_answers",
    "client_camera",
    "downsample_indices",
    "new_token",
    "page_spec",
    "pick_point",
    "pixel_ray",
    "world_to_projector_pixels",
]
