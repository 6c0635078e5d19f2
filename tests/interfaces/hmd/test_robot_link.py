"""Hand-guiding the simulated arm through the HMD bridge (robot-input conditions): a guide ray
at a seat point moves the arm there, a press records contacts on the seat that reach the
TaskModel, release lifts off; the arm's state goes out for drawing."""

from __future__ import annotations

import numpy as np
import pytest

import robot
import workpieces
from interfaces import get_condition
from interfaces.hmd import GuideAction, HmdClient, HmdServer, RobotLink, accepted_inputs
from workpieces.chair import seat_height


@pytest.fixture(scope="module")
def chair_cell():
    return robot.build_cell(workpieces.get("chair"))


def test_guiding_from_the_hmd_presses_contacts_onto_the_seat_and_into_the_task(
    chair_cell, token, make_session
):
    chair_cell.reset()
    driver = robot.MujocoDriver(chair_cell)
    s = workpieces.get("chair").sample_surface(0.01, seed=0)
    with HmdServer(token, max_points=len(s.points)) as server:
        session = make_session(server, get_condition("R-H"), s.points)
        link = RobotLink(server, driver)
        server.on_action = lambda a: (
            link.handle(a) if isinstance(a, GuideAction) else session.on_action(a)
        )
        server.show(session.view())
        with HmdClient(server.url, token) as c:
            c.wait_for("path")
            assert "guide" in c.accepts and "pick_ray" not in c.accepts
            i = int(np.argmin(np.linalg.norm(s.points - [0.1, 0.0, 0.2], axis=1)))
            p = s.points[i]
            assert s.region[i] in ("seat", "seat_area")
            origin = p + np.array([0.0, -0.6, 0.5])
            ack = c.request(
                {"type": "guide", "origin": origin.tolist(), "direction": (p - origin).tolist()}
            )
            assert ack["type"] == "ack", ack
            np.testing.assert_allclose(ack["point"], p, atol=1e-9)
            n = chair_cell.surface_normals(p[None])[0]
            np.testing.assert_allclose(ack["result"]["target"], p + 0.02 * n, atol=1e-9)
            driver.run_for(3.0)
            assert np.linalg.norm(driver.state().tcp_position - (p + 0.02 * n)) < 0.006
            assert len(link.take_contacts()) == 0  # hovering: nothing
            ack = c.request({"type": "guide", "target": p.tolist(), "press_force_n": 10.0})
            assert ack["result"]["press_force_n"] == 10.0
            driver.run_for(2.0)
            pts = link.take_contacts()
            assert len(pts) > 20
            assert np.abs(pts[:, :2] - p[:2]).max() < 0.01
            assert np.abs(pts[:, 2] - seat_height(pts[:, 0], pts[:, 1])).max() < 0.01
            assert driver.contacts()[-1].force_n == pytest.approx(10.0, abs=1.0)
            # the session feeds them to the task; the device sees them as contacts
            session.task.add_contact_points(pts)
            server.show(session.view())
            msg = c.wait_for("contacts")
            assert len(msg["points"]) == len(pts)
            # release: the pad lifts off and no more contacts come
            assert c.request({"type": "guide", "release": True})["type"] == "ack"
            driver.run_for(1.5)
            link.take_contacts()
            driver.run_for(1.0)
            assert len(link.take_contacts()) == 0
            link.publish()
            rob = c.wait_for("robot")
            st = driver.state()
            assert rob["mode"] == "hand_guiding" and len(rob["links"]) == 10
            np.testing.assert_allclose(rob["links"], st.link_positions)
            np.testing.assert_allclose(rob["tcp"], st.tcp_position)
            bad = c.request({"type": "guide", "target": p.tolist(), "press_force_n": 500})
            assert bad["code"] == "bad_message" and "guide.press_force_n" in bad["message"]
            bad = c.request({"type": "guide", "release": True, "target": p.tolist()})
            assert bad["code"] == "bad_message" and "exactly one of" in bad["message"]


def test_the_robot_link_publishes_from_its_thread(chair_cell, token):
    chair_cell.reset()
    driver = robot.MujocoDriver(chair_cell)
    with HmdServer(token) as server, HmdClient(server.url, token) as c:
        link = RobotLink(server, driver, rate_hz=50.0)
        link.start()
        try:
            assert c.wait_for("robot", timeout_s=5.0)["mode"] == "hold"
        finally:
            link.stop()


def test_guiding_is_accepted_only_with_robot_input_in_the_contacts_stage(fake_view):
    pts = np.zeros((0, 3))
    for name, stage, ok in (
        ("R-H", "contacts", True),
        ("R-X", "contacts", True),
        ("H-H", "contacts", False),
        ("T-T", "contacts", False),
        ("R-H", "edit", False),
    ):
        assert ("guide" in accepted_inputs(fake_view(stage, get_condition(name), pts))) is ok
