"""The live robot's loose ends (issue 9): the arm drawn from its MuJoCo geoms posed by the
driver's state, the contacts still pending when Done is pressed handed over (not dropped), and
the console's own handle guiding the same arm."""

from __future__ import annotations

import time

import numpy as np
import pytest
from web_sessions import UP, wait_until
from web_sessions import live_threads as _ours
from web_sessions import seat as _seat

import robot
import workpieces
from interfaces import get_condition
from interfaces.participant import ContactInput, Done, View
from interfaces.web import SessionAborted
from workpieces.chair import seat_height

_wait = wait_until


@pytest.fixture
def live_setup(make_live, chair):
    """A session whose strokes are handed over only after 60 s: every contact stays pending."""
    s = make_live(lift_off_s=60.0, flush_s=60.0)
    return s.live, s.bp, s.pool, chair[2], chair[1]


def _drawn_poses(live, prefix=""):
    names = [g.name for g in live._geoms]
    pos = np.array([live._handles[f"{prefix}arm/{n}"].position for n in names])
    wxyz = np.array([live._handles[f"{prefix}arm/{n}"].wxyz for n in names])
    return names, pos, wxyz


def test_done_hands_over_the_pending_contacts_and_the_arm_is_its_mujoco_geoms(live_setup):
    live, bp, pool, cloud, cell = live_setup
    cond = get_condition("R-T")
    first = _seat(0.0, 0.0)[None]  # a contact the runner has already: the Done button shows
    fut = pool.submit(bp.contacts, View("contacts", cond, first, object_points=cloud))
    _wait(lambda: live.active and "done" in bp.page.get("buttons", []), 30, "the driver starts")
    centre = live.centre
    # the arm: every robot geom of the cell (links, sensor, sander, pad) as a mesh, in both
    # the tablet's and the console's scene
    geoms = robot.robot_geoms(cell.model)
    assert [g.name for g in live._geoms] == [g.name for g in geoms] and len(geoms) >= 10
    assert "arm" not in live._handles  # no polyline for a MuJoCo driver
    # in the air 5 cm above the seat: drawn poses = MuJoCo's own geom poses of the cell
    above = _seat(0.1, 0.0) + 0.05 * UP
    live.move_handle(above - centre)
    _wait(lambda: np.linalg.norm(live.driver.state().tcp_position - above) < 0.01, 20, "follow")
    time.sleep(0.6)  # at rest: the drawing (25 Hz) has caught up
    ids = [g.id for g in geoms]
    truth_pos = cell.data.geom_xpos[ids] - centre
    for prefix in ("", "console/"):
        _, pos, wxyz = _drawn_poses(live, prefix)
        np.testing.assert_allclose(pos, truth_pos, atol=3e-3)
        for j, g in enumerate(ids):
            R = cell.data.geom_xmat[g].reshape(3, 3)
            w, x, y, z = wxyz[j] / np.linalg.norm(wxyz[j])
            Rq = np.array(
                [
                    [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                    [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                    [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
                ]
            )
            np.testing.assert_allclose(Rq, R, atol=0.02)
    assert live.driver.contacts() == []
    # press (handle 2 cm below the seat) and press Done while the pad is still down: the
    # stroke is not handed over yet (60 s) and must not be dropped
    live.move_handle(_seat(0.1, 0.0) - 0.02 * UP - centre)
    _wait(lambda: len(live.driver.contacts()) >= 10, 30, "the pad presses on the seat")
    assert not fut.done()
    driver = live.driver
    bp.skip()  # the console's "next" presses Done
    act = fut.result(10)
    assert not live.active and _ours() == []  # the robot stopped: nothing comes after
    recorded = driver.contacts()
    assert isinstance(act, ContactInput) and act.source == "robot"
    np.testing.assert_allclose(act.points, np.array([c.point for c in recorded]))
    assert act.meta["force_min_n"] > 3.0
    heights = act.points[:, 2] - seat_height(act.points[:, 0], act.points[:, 1])
    assert heights.min() > -0.005 and heights.max() < 0.01
    # the runner adds them and asks again: Done at once, and the robot stays off
    pts = np.vstack([first, act.points])
    done = pool.submit(bp.contacts, View("contacts", cond, pts, object_points=cloud)).result(5)
    assert isinstance(done, Done) and not live.active and live._handles == {}


def test_done_without_pending_contacts_is_done_and_console_drags_guide_the_arm(live_setup):
    live, bp, pool, _, _ = live_setup
    cond = get_condition("R-X")  # no display for the participant; the console sees the part
    fut = pool.submit(bp.contacts, View("contacts", cond, _seat(0.0, 0.0)[None]))
    _wait(lambda: live.active and "done" in bp.page.get("buttons", []), 30, "the driver starts")
    assert "console/world" in live._handles and "console/handle" in live._handles
    start = live.driver.state().tcp_position
    target = start + np.array([0.0, 0.08, 0.05])  # free air
    live.move_handle(target - live.centre, page="console")
    # the participant's handle follows the console's (one hand)
    np.testing.assert_allclose(live._handles["handle"].position, target - live.centre, atol=1e-6)
    _wait(lambda: np.linalg.norm(live.driver.state().tcp_position - target) < 0.01, 20, "follow")
    with pytest.raises(ValueError, match="page must be 'tablet' or 'console'"):
        live.move_handle(target, page="projector")
    bp.skip()
    assert isinstance(fut.result(10), Done)  # nothing pending: Done at once
    assert not live.active and _ours() == []


@pytest.mark.browser
@pytest.mark.slow
def test_the_tablet_picture_of_the_arm_changes_when_the_arm_moves(live_setup, tmp_path):
    pytest.importorskip("PIL")
    from chromium import (
        ARGS,
        CHROMIUM,
        clip_of,
        pixels,
        sync_playwright_api,
        viser_camera,
    )

    from interfaces.participant import display_camera

    sync_api = sync_playwright_api()
    live, bp, pool, _, _ = live_setup
    # R-X: no cloud on the page, the workpiece's mesh in grey (a lighter page to render)
    cond = get_condition("R-X")
    camera = display_camera(get_condition("R-T"), workpieces.get("chair"))
    T = camera.T_world_camera  # the participant's view (R-X draws no cloud to aim it by)
    iv = bp.server.tablet.initial_camera
    iv.position, iv.look_at, iv.up = tuple(T[:3, 3]), tuple(T[:3, 3] + T[:3, 2]), tuple(-T[:3, 1])
    fut = pool.submit(bp.contacts, View("contacts", cond, np.empty((0, 3)), camera=camera))
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            # a small page: SwiftShader renders on the page's main thread, which every
            # Playwright call waits for
            page = browser.new_page(viewport={"width": 640, "height": 480})
            page.set_default_timeout(90_000)
            page.goto(bp.server.url())
            page.wait_for_function("document.body.dataset.step === 'contacts'", timeout=60_000)
            viser_camera(bp.server.tablet)
            assert live.active
            clip = clip_of(page)

            # the page answers Playwright once its first frames (the arm among them) are drawn
            still = pixels(page.screenshot(clip=clip, path=str(tmp_path / "arm_still.png")))
            page.wait_for_timeout(500)
            before = pixels(
                page.screenshot(clip=clip, path=str(tmp_path / "arm_before.png"))
            )  # the arm at rest: the same picture
            # the scene may still be arriving (a fresh-clone CI run saw 17,956 pixels change
            # between the first two pictures): take them again, for at most 10 s, until the
            # page has settled; the assertions below are unchanged
            deadline = time.monotonic() + 10.0
            while (
                int((np.abs(before - still).sum(axis=2) > 60).sum()) > 500
                and time.monotonic() < deadline
            ):
                still = before
                page.wait_for_timeout(500)
                before = pixels(page.screenshot(clip=clip, path=str(tmp_path / "arm_before.png")))
            start = live.driver.state().tcp_position
            target = start + np.array([0.0, 0.15, 0.1])  # free air, away from the seat
            live.move_handle(target - live.centre)
            _wait(
                lambda: np.linalg.norm(live.driver.state().tcp_position - target) < 0.01,
                20,
                "follow",
            )

            # the arm is there (within 1 cm): its picture, drawn at 25 Hz, moved with it
            after = pixels(page.screenshot(clip=clip, path=str(tmp_path / "arm_after.png")))
        finally:
            browser.close()
    assert not fut.done() and live.driver.contacts() == []
    bp.abort("end")  # no contacts call left waiting
    with pytest.raises(SessionAborted):
        fut.result(10)
    changed = int((np.abs(after - before).sum(axis=2) > 60).sum())
    unchanged = int((np.abs(before - still).sum(axis=2) > 60).sum())
    assert before.std() > 10 and changed > 2000, changed  # the picture moved with the arm
    assert unchanged < changed / 20, (unchanged, changed)  # and only because the arm moved
