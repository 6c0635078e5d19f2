"""BrowserParticipant without a browser: what it accepts, refuses, and how the console stops it."""

from __future__ import annotations

import queue
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from web_sessions import wait_step as _wait_step

import robot
from interfaces import get_condition
from interfaces.participant import ContactInput, Done, View
from interfaces.web import BrowserParticipant, SessionAborted
from study.cli import CommandError

GRID = np.c_[np.mgrid[-0.1:0.1001:0.02, -0.1:0.1001:0.02].reshape(2, -1).T, np.zeros(121)]


@pytest.fixture
def setup(make_session):
    source: queue.Queue = queue.Queue()
    s = make_session(contact_source=source, poll_s=0.02)
    return s.server, s.bp, s.pool, source


def _click(point):
    """A viser click event whose ray passes through ``point`` (scene frame = world - centre)."""
    cam = SimpleNamespace(fov=1.0, image_height=600)
    origin = np.asarray(point) - GRID.mean(axis=0) + np.array([0.0, 0.0, 0.5])
    return SimpleNamespace(
        client=SimpleNamespace(camera=cam),
        ray_origin=tuple(origin),
        ray_direction=(0.0, 0.0, -1.0),
        screen_pos=(0.5, 0.5),
    )


def test_a_tap_is_refused_with_robot_input_and_the_robot_source_is_taken(setup):
    _, bp, pool, source = setup
    view = View("contacts", get_condition("R-T"), np.empty((0, 3)), object_points=GRID)
    fut = pool.submit(bp.contacts, view)
    _wait_step(bp, "contacts")
    bp._on_click(_click(GRID[60]))  # a tap on the tablet in a robot-input condition
    time.sleep(0.2)
    assert not fut.done()
    stroke = robot.Stroke(GRID[:3])
    source.put(ContactInput("robot", strokes=(stroke,)))
    got = fut.result(5)
    assert got.source == "robot" and got.strokes == (stroke,)


def test_a_tablet_tap_returns_the_picked_cloud_point(setup):
    _, bp, pool, _ = setup
    view = View("contacts", get_condition("T-T"), np.empty((0, 3)), object_points=GRID)
    fut = pool.submit(bp.contacts, view)
    _wait_step(bp, "contacts")
    bp._on_click(_click(GRID[37] + [0.001, 0.0, 0.0]))
    np.testing.assert_allclose(fut.result(5).points, GRID[None, 37])


def test_messages_for_hidden_buttons_or_stale_pages_are_refused(setup):
    _, bp, pool, _ = setup
    view = View("contacts", get_condition("T-T"), np.empty((0, 3)), object_points=GRID)
    fut = pool.submit(bp.contacts, view)
    _wait_step(bp, "contacts")
    seq = bp.page["seq"]
    assert "not available" in bp._check({"type": "action", "name": "done", "seq": seq})
    assert "out of date" in bp._check({"type": "action", "name": "done", "seq": seq - 1})
    assert "no questionnaire" in bp._check({"type": "submit", "questionnaire": "tlx", "seq": seq})
    assert bp._check({"type": "hello", "seq": seq}) == "unknown message"
    # with a contact the Done button is offered and accepted
    bp.abort("test")
    with pytest.raises(SessionAborted):
        fut.result(5)
    view = View("contacts", get_condition("T-T"), GRID[:1], object_points=GRID)
    fut = pool.submit(bp.contacts, view)
    t0 = time.monotonic()
    while bp.page.get("seq") == seq or "done" not in bp.page["buttons"]:
        assert time.monotonic() - t0 < 5
        time.sleep(0.01)
    assert bp._check({"type": "action", "name": "done", "seq": bp.page["seq"]}) is None
    bp.skip()  # the console's "next"
    assert isinstance(fut.result(5), Done)


def test_abort_interrupts_a_questionnaire_and_rect_select_is_only_live_in_edit(setup):
    _, bp, pool, _ = setup
    fut = pool.submit(bp.answer, "understanding", ["q1", "q2", "q3", "q4", "q5"])
    _wait_step(bp, "questionnaire")
    bp._on_rect(SimpleNamespace())  # not the edit step: ignored before touching the event
    bp.abort("experimenter stopped it")
    with pytest.raises(SessionAborted, match="experimenter stopped it"):
        fut.result(5)
    assert bp.page["page"] == "wait"


def test_session_command_refuses_a_participant_outside_the_plan(tmp_path):
    from study import Store
    from study.cli_session import _projector, serve

    root = Path(__file__).parents[3]
    store = Store.create(tmp_path / "s", root / "protocols" / "chair_sanding.yaml")
    store.close()
    with pytest.raises(CommandError, match="not in the plan"):
        serve(tmp_path / "s", "P09", port=0)
    bad = tmp_path / "proj.yaml"
    bad.write_text("K: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\nwidth: 10\n")
    with pytest.raises(CommandError, match="missing keys"):
        _projector(str(bad))
    with pytest.raises(CommandError, match="no such file"):
        _projector(str(tmp_path / "none.yaml"))


def test_hmd_input_takes_page_taps_only_without_an_hmd_client(setup):
    server, bp, pool, source = setup
    view = View("contacts", get_condition("H-H"), np.empty((0, 3)), object_points=GRID)
    fut = pool.submit(bp.contacts, view)  # an HMD client is connected (contact_source)
    _wait_step(bp, "contacts")
    bp._on_click(_click(GRID[60]))
    time.sleep(0.2)
    assert not fut.done()
    source.put(ContactInput("hmd", points=GRID[5:6]))
    assert fut.result(5).source == "hmd"
    emulated = BrowserParticipant(server, poll_s=0.02)  # no HMD client: page taps stand in
    fut = pool.submit(emulated.contacts, view)
    t0 = time.monotonic()
    while emulated.page.get("step") != "contacts":
        assert time.monotonic() - t0 < 5
        time.sleep(0.01)
    assert "HMD emulation" in emulated.page["message"]
    emulated._on_click(_click(GRID[60]))
    got = fut.result(5)
    assert got.source == "hmd"
    np.testing.assert_allclose(got.points, GRID[None, 60])


def test_a_call_a_test_left_waiting_is_ended_and_the_next_call_runs(setup):
    """The test pools' `end` (tests/web_sessions.py): the call no page answered is aborted,
    the one queued behind it cancelled, and the participant's next call waits for input."""
    _, bp, pool, source = setup
    view = View("contacts", get_condition("R-T"), np.empty((0, 3)), object_points=GRID)
    waiting = pool.submit(bp.contacts, view)
    queued = pool.submit(bp.answer, "ueq", None)
    _wait_step(bp, "contacts")
    pool.end(bp)
    with pytest.raises(SessionAborted):
        waiting.result(0)
    assert queued.cancelled()
    nxt = pool.submit(bp.contacts, view)  # no abort left over: it waits for its input
    time.sleep(0.3)
    assert not nxt.done()
    source.put(Done())
    assert isinstance(nxt.result(5), Done)
