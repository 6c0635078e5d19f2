"""The live simulated robot of the robot-input conditions (interfaces.web.LiveRobot): dragging the
page's handle hand-guides a real-time MujocoDriver on the chair cell; contacts above 3 N reach
the TaskModel as robot input, on the seat; none in free air; no thread outlives the step."""

from __future__ import annotations

import time

import numpy as np
import pytest
from chromium import ARGS, CHROMIUM, drag_until, page_xy, pixels, sync_playwright_api, viser_camera
from web_sessions import LIVE_THREADS as THREADS
from web_sessions import UP, Calls, assert_pressed_on_seat, wait_until
from web_sessions import live_threads as _ours
from web_sessions import seat as _seat

import robot
import workpieces
from interfaces import get_condition
from interfaces.participant import ContactInput, Done, View
from interfaces.task import TaskConfig, TaskModel
from interfaces.web import BrowserParticipant, LiveRobot, SessionAborted, Tokens, WebServer
from workpieces.chair import seat_height


@pytest.fixture
def setup(make_live, chair):
    s = make_live()
    return s.live, s.bp, s.pool, chair[2]


_wait = wait_until


def test_dragging_the_handle_onto_the_seat_gives_the_task_contacts_above_3_n_on_the_seat(setup):
    live, bp, pool, cloud = setup
    view = View("contacts", get_condition("R-T"), np.empty((0, 3)), object_points=cloud)
    fut = pool.submit(bp.contacts, view)
    _wait(lambda: live.active and bp.page.get("step") == "contacts", 30, "the driver starts")
    assert sorted(_ours()) == sorted(THREADS)  # real-time stepping and drawing
    centre = live.centre
    np.testing.assert_allclose(centre, bp._centre)  # the page's scene frame
    # in the air, 5 cm above the seat (the hand walks there at 0.1 m/s): no contact
    above = _seat(0.1, 0.0) + 0.05 * UP
    live.move_handle(above - centre)
    _wait(lambda: np.linalg.norm(live.driver.state().tcp_position - above) < 0.01, 20, "follow")
    time.sleep(1.0)
    assert not fut.done() and live.driver.contacts() == []
    # the arm is drawn from the MuJoCo state (its geoms' meshes; poses checked in
    # test_robot_input_live.py): the pad's mesh is at the TCP
    frames = live.frames
    pad = np.asarray(live._handles["arm/pad"].position)
    np.testing.assert_allclose(pad, live.driver.state().tcp_position - centre, atol=0.01)
    # drawn continuously (~25 Hz asked): 8 more frames arrive. The rate itself is a speed
    # figure, not a unit-test assertion: at 1 s a starved CI core drew 4 (flake branch)
    _wait(lambda: live.frames - frames >= 8, 10, "8 more arm frames drawn")
    # the handle 2 cm below the seat: the hand's spring presses the pad on (about 8 N)
    live.move_handle(_seat(0.1, 0.0) - 0.02 * UP - centre)
    act = fut.result(30)
    # the tool stays on the seat's top (the handle is nearer the seat's underside there)
    assert live.driver.state().tcp_rotation[2, 2] < -0.95
    assert isinstance(act, ContactInput) and act.source == "robot" and not act.strokes
    pts = act.points
    assert pts is not None and len(pts) >= 5
    # recorded above 3 N; the meta is rounded to 1 mN, so 3.0003 N reads 3.0 (a CI run)
    assert act.meta["force_min_n"] >= 3.0 and act.meta["force_mean_n"] > 3.0
    assert act.meta["recorded"] == len(pts)
    # on the seat surface (the pad centre, within a few mm) near where the handle went
    heights = pts[:, 2] - seat_height(pts[:, 0], pts[:, 1])
    assert heights.min() > -0.005 and heights.max() < 0.01
    assert np.abs(pts[:, :2] - [0.1, 0.0]).max() < 0.02
    task = TaskModel(cloud, TaskConfig(tau=0.005, seed=0))
    task.add_contact_points(pts)
    np.testing.assert_allclose(task.contact_points, pts)
    # lift the handle: the rest of the stroke comes in, then nothing more; the runner asks
    # again after every input and the driver keeps running through the step
    live.move_handle(above - centre)
    _wait(lambda: live.driver.state().tcp_position[2] > above[2] - 0.01, 20, "lift off")
    n = len(live.driver.contacts())
    assert all(c.force_n > 3.0 for c in live.driver.contacts())  # the threshold, unrounded
    time.sleep(1.0)
    assert len(live.driver.contacts()) == n  # in the air again: no contact
    view2 = View("contacts", get_condition("R-T"), pts, object_points=cloud)
    rest = pool.submit(bp.contacts, view2).result(10)  # the stroke's last contacts
    assert isinstance(rest, ContactInput) and rest.meta["force_min_n"] >= 3.0  # 1 mN steps
    assert len(pts) + len(rest.points) == n
    fut = pool.submit(bp.contacts, view2)
    _wait(lambda: "done" in bp.page.get("buttons", []), 10, "the Done button")
    time.sleep(0.5)
    assert live.active and not fut.done()
    bp.skip()  # the console's "next" presses Done
    assert isinstance(fut.result(10), Done)
    assert not live.active and _ours() == []
    assert "handle" not in live._handles


def test_the_handle_in_the_air_records_nothing_and_abort_leaves_no_thread(setup):
    live, bp, pool, _ = setup
    view = View("contacts", get_condition("R-X"), np.empty((0, 3)))  # R-X: no display
    fut = pool.submit(bp.contacts, view)
    _wait(lambda: live.active, 30, "the driver starts")
    assert "world" in live._handles  # the workpiece is drawn in place of the (hidden) cloud
    assert "demonstrate" not in bp.page["buttons"]  # no fallback given to this participant
    start = live.driver.state().tcp_position
    live.move_handle(
        start + np.array([0.0, 0.08, 0.05]) - live.centre
    )  # free air, away from the seat
    _wait(lambda: live.driver.state().tcp_position[1] > start[1] + 0.05, 20, "the arm follows")
    time.sleep(0.5)
    assert live.driver.contacts() == [] and live.poll() is None and not fut.done()
    bp.abort("the experimenter stopped it")
    with pytest.raises(SessionAborted):
        fut.result(10)
    assert not live.active and _ours() == [] and live._handles == {}


def test_a_step_change_ends_the_live_robot_and_the_fallback_button_stays(chair):
    _, cell, cloud = chair

    def make():
        cell.reset()
        return robot.MujocoDriver(cell)

    server = WebServer(Tokens("P01"))
    live = LiveRobot(server, make)
    stroke = ContactInput("robot", strokes=(robot.Stroke(cloud[:2]),))
    bp = BrowserParticipant(server, live_robot=live, demonstrate=lambda i: stroke, poll_s=0.02)
    pool = Calls()
    try:
        view = View("contacts", get_condition("R-H"), np.empty((0, 3)), object_points=cloud)
        fut = pool.submit(bp.contacts, view)
        _wait(lambda: "demonstrate" in bp.page.get("buttons", []), 30, "the fallback button")
        assert live.active
        server.participant_actions.put(
            {"type": "action", "name": "demonstrate", "seq": bp.page["seq"]}
        )
        assert fut.result(10) is stroke
        assert live.active  # still the contact step
        fut = pool.submit(bp.answer, "understanding", ["q1"])  # the runner moves on
        _wait(lambda: bp.page.get("page") == "questionnaire", 10, "the questionnaire")
        assert not live.active and _ours() == []
        bp.abort("end")
        with pytest.raises(SessionAborted):
            fut.result(10)
        # a tablet condition never starts the robot
        fut = pool.submit(bp.contacts, View("contacts", get_condition("T-T"), np.empty((0, 3))))
        _wait(lambda: bp.page.get("step") == "contacts", 10, "T-T contacts")
        assert not live.active
        bp.abort("end")
        with pytest.raises(SessionAborted):
            fut.result(10)
    finally:
        try:
            pool.end(bp)  # a call the failure left waiting
        finally:
            live.close()
            pool.shutdown(wait=False, cancel_futures=True)
            server.stop()
    assert _ours() == []


def test_bad_input_is_refused_with_what_was_wrong(chair):
    server = WebServer(Tokens("P01"))
    try:
        with pytest.raises(ValueError, match="rate_hz must be > 0"):
            LiveRobot(server, lambda: None, rate_hz=0)  # type: ignore[arg-type, return-value]
        live = LiveRobot(server, lambda: robot.MujocoDriver(chair[1]))
        with pytest.raises(RuntimeError, match="only in a robot-input contact step"):
            live.move_handle([0.0, 0.0, 0.0])
        live.guide_to([0.0, 0.0, 0.0])  # a late drag after the step: ignored
        live.begin(np.zeros(3))
        with pytest.raises(ValueError, match="finite"):
            live.guide_to([np.nan, 0.0, 0.0])
        live.end()
        live.end()  # repeatable
    finally:
        server.stop()
    assert _ours() == []


def test_the_hmd_bridge_guides_the_live_robot_in_r_h_and_gets_the_arm_state(setup):
    from interfaces.hmd import GuideAction
    from study.cli_session import HmdBridge

    live, bp, pool, cloud = setup
    vp = (np.array([0.8, 0.0, 0.9]), np.array([0.1, 0.0, 0.2]), UP)
    bridge = HmdBridge(bp, "t" * 32, "P01", host="127.0.0.1", port=0, viewpoint=vp, live=live)
    bridge.start()
    try:
        bridge.begin(get_condition("R-H"))
        fut = pool.submit(
            bp.contacts,
            View("contacts", get_condition("R-H"), np.empty((0, 3)), object_points=cloud),
        )
        _wait(lambda: live.active and bridge._stage == "contacts", 30, "R-H contact step")
        seat = _seat(0.1, 0.0)
        ack = bridge._act(GuideAction(seat, 0.0, False))  # hover 2 cm above the seat point
        np.testing.assert_allclose(ack["target"], seat + 0.02 * UP, atol=1e-3)  # curved seat
        _wait(
            lambda: np.linalg.norm(live.driver.state().tcp_position - ack["target"]) < 0.01,
            20,
            "hover",
        )
        assert live.driver.contacts() == []
        assert '"robot"' in bridge.server._state.get("robot", "")  # the arm goes to the device
        bridge._act(GuideAction(seat, 8.0, False))  # press 8 N there
        act = fut.result(30)
        assert act.source == "robot" and act.meta["force_min_n"] > 3.0
        heights = act.points[:, 2] - seat_height(act.points[:, 0], act.points[:, 1])
        assert np.abs(heights).max() < 0.01
        ack = bridge._act(GuideAction(None, 0.0, True))  # release: lift along the tool axis
        assert ack["target"][2] > seat[2] + 0.04
        bridge.begin(get_condition("H-H"))  # HMD input: picks, not guiding
        with pytest.raises(ValueError, match="only in the contact step of a robot-input"):
            bridge._act(GuideAction(seat, 0.0, False))
        bridge.begin(get_condition("T-T"))  # no HMD at all
        with pytest.raises(ValueError, match="uses no HMD"):
            bridge._act(GuideAction(seat, 0.0, False))
        bp.abort("end")
        with pytest.raises(SessionAborted):
            pool.submit(bp.contacts, View("contacts", get_condition("R-H"), act.points)).result(10)
    finally:
        bridge.stop()
    assert _ours() == []


@pytest.mark.browser
@pytest.mark.slow
def test_a_mouse_drag_of_the_handle_in_chromium_presses_the_pad_onto_the_seat(setup, tmp_path):

    from interfaces.participant import display_camera

    sync_api = sync_playwright_api()
    live, bp, pool, cloud = setup
    cond = get_condition("R-T")
    camera = display_camera(cond, workpieces.get("chair"))
    # a twelfth of the scan on the page: the cloud is not what this test checks, and
    # SwiftShader draws every frame of the moving arm on the page's main thread, which every
    # Playwright call waits for
    view = View("contacts", cond, np.empty((0, 3)), object_points=cloud[::12], camera=camera)
    fut = pool.submit(bp.contacts, view)
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page(viewport={"width": 640, "height": 480})
        page.set_default_timeout(90_000)
        page.goto(bp.server.url())
        page.wait_for_function("document.body.dataset.step === 'contacts'", timeout=60_000)
        cam = viser_camera(bp.server.tablet)
        assert live.active
        tcp = live.driver.state().tcp_position
        # grab the gizmo's z arrow (9 cm up the handle) and pull it 10 cm down: 2 cm below
        # the seat under the pad
        start, end = page_xy(page, cam, live.centre, [tcp + 0.09 * UP, tcp - 0.01 * UP])
        h0 = np.array(live._handles["handle"].position)

        def moved() -> np.ndarray:
            return np.array(live._handles["handle"].position) - h0

        drag_until(page, start, end, lambda: np.linalg.norm(moved()) > 0.01)
        act = fut.result(60)
        moved_by = moved()
        img = pixels(page.screenshot(path=str(tmp_path / "drag.png")))
        browser.close()
    # viser fired the handle's callback from the browser: straight down, about 10 cm
    assert np.abs(moved_by[:2]).max() < 1e-6 and -0.13 < moved_by[2] < -0.07, moved_by
    assert_pressed_on_seat(act, tcp)
    assert img.std() > 10  # not blank
