"""A bridge wired to a real TaskModel, as a session would wire it (shared by the HMD tests)."""

from __future__ import annotations

import secrets
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from interfaces import Condition, TaskConfig, TaskModel, get_condition
from interfaces.hmd import CropAction, GuideAction, HmdServer, PickAction, RobotLink, StepAction

STEPS = ("contacts", "edit", "plan_validate")


def table_and_wall() -> np.ndarray:
    """A 40 x 40 cm table patch at z = 0 (1 cm grid, 1681 points) and a wall at x = 0.25 m."""
    g = np.round(np.arange(-0.2, 0.2001, 0.01), 6)
    X, Y = np.meshgrid(g, g)
    plane = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    Yw, Zw = np.meshgrid(g, np.round(np.arange(0.02, 0.2001, 0.01), 6))
    wall = np.column_stack([np.full(Yw.size, 0.25), Yw.ravel(), Zw.ravel()])
    return np.vstack([plane, wall])


@dataclass(frozen=True, eq=False)
class FakeView:
    """Stands for the runner's `interfaces.View`: only the fields the bridge reads."""

    stage: str
    condition: Condition | None
    contact_points: np.ndarray
    object_points: np.ndarray | None = None
    inlier_mask: np.ndarray | None = None
    model: str | None = None
    model_params: Any = None
    surface: Any = None
    path: Any = None
    message: str = ""
    validation: Any = None


class Session:
    """Applies the bridge's actions to a TaskModel and shows the result (a minimal session)."""

    def __init__(self, server: HmdServer, condition: Condition, cloud: np.ndarray) -> None:
        self.server, self.condition = server, condition
        self.task = TaskModel(cloud, TaskConfig(seed=0, tool="detail50"))
        self.stage = "contacts"
        server.on_action = self.on_action

    def view(self) -> FakeView:
        t, c = self.task, self.condition
        f: dict[str, Any] = {"object_points": t.object_points}
        if t.stage_ready("segmentation") and c.gives_feedback:
            f["inlier_mask"] = t.segmentation.object_inliers
            if c.model_overlay:
                f["model"], f["model_params"] = t.segmentation.model, t.segmentation.params
        if self.stage in ("edit", "plan_validate"):
            f["surface"] = t.cropped
        if self.stage == "plan_validate":
            f["path"] = t.path
        return FakeView(self.stage, c, t.contact_points.copy(), **f)

    def on_action(self, action: Any) -> dict[str, Any]:
        if isinstance(action, PickAction):
            self.task.add_contact_points(action.points)
        elif isinstance(action, CropAction):
            self.task.crop(action.edit)
        elif isinstance(action, StepAction) and action.command == "undo":
            if self.stage == "edit":
                self.task.undo_crop()
            else:
                self.task.undo_contact_points()
        elif isinstance(action, StepAction) and action.command == "clear":
            self.task.remove_contact_points(list(range(len(self.task.contact_points))))
        elif isinstance(action, StepAction):
            self.stage = STEPS[min(STEPS.index(self.stage) + 1, len(STEPS) - 1)]
        self.server.show(self.view())
        return {"stage": self.stage, "contacts": len(self.task.contact_points)}


@pytest.fixture()
def token() -> str:
    return secrets.token_urlsafe(16)


@pytest.fixture()
def cloud() -> np.ndarray:
    return table_and_wall()


@pytest.fixture()
def fake_view() -> type[FakeView]:
    return FakeView


@pytest.fixture()
def make_session():
    return Session


@pytest.fixture()
def hh_session(token, cloud):
    """The H-H condition (points tapped in the HMD, continuous feedback), at the contacts step."""
    viewpoint = ([0.0, -0.75, 0.55], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    with HmdServer(
        token, max_points=1000, seed=1, session="P01/H-H", viewpoint=viewpoint
    ) as server:
        session = Session(server, get_condition("H-H"), cloud)
        server.show(session.view())
        yield session


@pytest.fixture()
def robot_session(token):
    """``with robot_session(driver, cloud, viewpoint) as (server, link)``: an R-H session on
    an HmdServer whose guide requests go to the driver through a `RobotLink`; the driver
    steps in real time and the link publishes the arm (both stopped on leaving)."""

    @contextmanager
    def make(driver, cloud, viewpoint):
        with HmdServer(token, max_points=len(cloud), viewpoint=viewpoint) as server:
            session = Session(server, get_condition("R-H"), cloud)
            link = RobotLink(server, driver, rate_hz=20.0)
            server.on_action = lambda a: (
                link.handle(a) if isinstance(a, GuideAction) else session.on_action(a)
            )
            server.show(session.view())
            driver.start()
            link.start()
            try:
                yield server, link
            finally:
                link.stop()
                driver.stop()

    return make
