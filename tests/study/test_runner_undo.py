"""Undo / clear of contact points and undo of a crop, and contacts a live robot recorded, as a
scripted participant sends them to the session runner: the task core's state after each action,
and the event logged for it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import interfaces
from interfaces import (
    ClearContacts,
    ContactInput,
    CropEdit,
    Done,
    TaskError,
    UndoContacts,
    UndoCrop,
)
from study import Store
from study.commands.simulate import prepare
from study.runner import environment, run_session

PROTOCOL = """\
kind: study
title: undo (tests)
workpiece: chair
target: seat_area
sensor: hmd
task:
  tau: 0.02
  iterations_per_update: 10
  poisson_depth: 6
conditions: [T-T, R-T]
counterbalancing:
  design: latin
  seed: 0
steps: [contacts, edit]
questionnaires:
  after_each: []
participants: 1
"""


class _Scripted:
    """Plays a fixed list of contact actions, then a fixed list of edit actions; records the
    number of contact points and the surface area it was shown before each call."""

    def __init__(self, contacts: list[Any], edits: list[Any]) -> None:
        self.script_contacts, self.script_edits = list(contacts), list(edits)
        self.seen_contacts: list[int] = []
        self.seen_area: list[float] = []

    def contacts(self, view: interfaces.View) -> Any:
        self.seen_contacts.append(len(view.contact_points))
        return self.script_contacts.pop(0) if self.script_contacts else Done()

    def edit(self, view: interfaces.View) -> Any:
        assert view.surface is not None
        self.seen_area.append(view.surface.area_m2)
        if not self.script_edits:
            return Done()
        act = self.script_edits.pop(0)
        return act(view) if callable(act) else act

    def approve(self, view: interfaces.View) -> bool:
        return True

    def answer(self, questionnaire: str, items: Any) -> dict[str, float]:
        return {}

    def observe(self, view: interfaces.View) -> None:
        pass

    def think_time_s(self) -> float:
        return 0.5


@pytest.fixture(scope="module")
def env() -> Any:
    return environment("chair", "seat_area", "hmd", 0)


@pytest.fixture
def store(tmp_path: Path) -> Any:
    proto = tmp_path / "p.yaml"
    proto.write_text(PROTOCOL)
    s = Store.open(prepare(None, str(proto), str(tmp_path / "s"), 1, 7))
    yield s
    s.close()


def _seat(env: Any, k: int) -> np.ndarray:
    """k well-spread ground-truth seat points."""
    seat = env.points[env.truth]
    rng = np.random.default_rng(0)
    return seat[rng.choice(len(seat), size=k, replace=False)]


def _events(store: Any, kind: str) -> list[dict[str, Any]]:
    ev = store.events()
    return list(ev[ev["type"] == kind]["payload"])


def test_undo_and_clear_contacts(store: Any, env: Any) -> None:
    pts = _seat(env, 8)
    script = [
        ContactInput("tablet", points=pts[:4]),
        ContactInput("tablet", points=pts[4:6]),
        UndoContacts(),  # back to the first 4
        ClearContacts(),  # none
        ClearContacts(),  # nothing to clear: refused, asked again
        ContactInput("tablet", points=pts[6:8]),
        ContactInput("tablet", points=pts[:3]),
    ]
    p = _Scripted(script, [])
    out = run_session(store, "P01", interfaces.get_condition("T-T"), p, seed=1, env=env)
    assert p.seen_contacts[:8] == [0, 4, 6, 4, 0, 0, 2, 5]
    assert out["contact_points"] == 5
    undo = _events(store, "undo_contacts")
    assert undo == [{"removed": 2, "contacts": 4}]
    assert _events(store, "clear_contacts") == [{"removed": 4, "contacts": 0}]
    refused = _events(store, "clear_contacts_refused")
    assert len(refused) == 1 and "no contact points" in refused[0]["message"]
    # the contact points left are exactly the last two inputs, in order
    segs = _events(store, "segmentation")
    assert [s["contacts"] for s in segs] == [4, 6, 4, 2, 5]


def test_undo_contacts_with_nothing_to_undo_is_refused(store: Any, env: Any) -> None:
    p = _Scripted([UndoContacts(), ContactInput("tablet", points=_seat(env, 4))], [])
    run_session(store, "P01", interfaces.get_condition("T-T"), p, seed=1, env=env)
    refused = _events(store, "undo_contacts_refused")
    assert len(refused) == 1 and "nothing to undo" in refused[0]["message"]
    assert p.seen_contacts[:2] == [0, 0]


def _half_crop(view: interfaces.View) -> CropEdit:
    cam = view.camera
    return CropEdit(screen_rect=(0.0, 0.0, cam.width / 2, cam.height), camera=cam)


def test_undo_crop_restores_the_surface(store: Any, env: Any) -> None:
    p = _Scripted(
        [ContactInput("tablet", points=_seat(env, 6))],
        [_half_crop, UndoCrop(), UndoCrop()],  # the second undo has nothing to undo
    )
    run_session(store, "P01", interfaces.get_condition("T-T"), p, seed=1, env=env)
    full, cropped, restored, again = p.seen_area[:4]
    assert cropped < 0.9 * full
    assert restored == pytest.approx(full, rel=1e-12)
    assert again == pytest.approx(full, rel=1e-12)
    (ev,) = _events(store, "undo_crop")
    assert ev["edits"] == 0 and ev["area_m2"] == pytest.approx(round(full, 5))
    (refused,) = _events(store, "undo_crop_refused")
    assert "no crop to undo" in refused["message"]


def test_the_runner_refuses_an_unknown_action(store: Any, env: Any) -> None:
    p = _Scripted([UndoCrop()], [])  # an S2 action in S1
    run_session(store, "P01", interfaces.get_condition("T-T"), p, seed=1, env=env)
    (err,) = _events(store, "error")
    assert err["step"] == "contacts" and "UndoContacts" in err["message"]


# ----------------------------------------------------------------- contacts a live robot recorded
def test_a_robot_input_carries_strokes_or_recorded_points() -> None:
    import robot

    stroke = robot.Stroke(np.array([[0.0, 0.0, 0.4], [0.1, 0.0, 0.4]]), press_force_n=10.0)
    with pytest.raises(TaskError, match=r"either strokes .* or the points"):
        ContactInput("robot")
    with pytest.raises(TaskError, match="not both"):
        ContactInput("robot", points=np.zeros((1, 3)), strokes=(stroke,))
    with pytest.raises(TaskError, match=r"\(k, 3\).*shape \(2, 2\)"):
        ContactInput("robot", points=np.zeros((2, 2)))
    samples = [
        robot.DriverContact(np.array([0.1, 0.0, 0.4]), 5.0, np.array([0, 0, 1.0]), 1.0),
        robot.DriverContact(np.array([0.1, 0.01, 0.4]), 7.0, np.array([0, 0, 1.0]), 1.5),
    ]
    got = ContactInput.from_robot(samples)
    np.testing.assert_array_equal(got.points, [[0.1, 0.0, 0.4], [0.1, 0.01, 0.4]])
    assert got.strokes == () and got.source == "robot"
    assert got.meta == {"recorded": 2.0, "force_mean_n": 6.0, "duration_s": 0.5}
    assert ContactInput.from_robot(np.ones((4, 3))).points.shape == (4, 3)
    assert ContactInput.from_robot([]).points.shape == (0, 3)  # nothing pressed hard enough


class _LiveRobot(_Scripted):
    """Hand-guides a live `robot.MujocoDriver` on the session's own cell: presses the seat at
    each spot, then hands over what the driver recorded (contacts above 3 N)."""

    def __init__(self, driver: Any, spots: list[np.ndarray]) -> None:
        super().__init__([], [])
        self.driver, self.spots = driver, list(spots)
        self.handed: list[np.ndarray] = []

    def contacts(self, view: interfaces.View) -> Any:
        self.seen_contacts.append(len(view.contact_points))
        if not self.spots:
            return Done()
        spot = self.spots.pop(0)
        up = np.array([0.0, 0.0, 1.0])
        self.driver.set_mode("hand_guiding")
        self.driver.guide(spot + 0.04 * up, normal=up)
        self.driver.run_for(1.5)
        self.driver.guide(spot - 0.02 * up, normal=up)  # the spring presses about 8 N
        self.driver.run_for(1.0)
        self.driver.guide(spot + 0.04 * up, normal=up)
        self.driver.run_for(0.5)
        got = self.driver.contacts()
        self.driver.clear_contacts()
        self.handed.append(np.array([c.point for c in got]).reshape(-1, 3))
        return ContactInput.from_robot(got)


def test_contacts_a_live_robot_recorded_are_added_as_they_are(store: Any, env: Any) -> None:
    import robot
    from workpieces.chair import seat_height

    def seat(x: float, y: float) -> np.ndarray:
        return np.array([x, y, float(seat_height(np.array([x]), np.array([y]))[0])])

    env.cell.reset()
    driver = robot.MujocoDriver(env.cell)
    p = _LiveRobot(driver, [seat(0.1, 0.0), seat(-0.05, 0.08), seat(0.0, -0.1)])
    out = run_session(store, "P01", interfaces.get_condition("R-T"), p, seed=1, env=env)
    handed = p.handed
    assert all(len(h) > 5 for h in handed)  # every press recorded contacts
    live = _events(store, "robot_contacts")
    assert [e["recorded"] for e in live] == [len(h) for h in handed]
    assert all(e["force_mean_n"] > 3.0 for e in live)
    for e, h in zip(live, handed, strict=True):
        np.testing.assert_allclose(e["points"], h, atol=1e-4)
    types = set(store.events()["type"])
    assert "demonstration" not in types and "error" not in types  # nothing replayed, no failure
    assert out["contact_points"] == sum(len(h) for h in handed)
    assert p.seen_contacts == [
        0,
        len(handed[0]),
        len(handed[0]) + len(handed[1]),
        out["contact_points"],
    ]
