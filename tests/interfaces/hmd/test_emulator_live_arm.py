"""Protocol version 3: the live arm of the robot-input conditions as MuJoCo draws it.

The ``robot`` message carries every robot geom (links, F/T sensor, sander, pad) with its world
pose now, the tablet's picture of the arm (`robot.geom_poses` of the driver's joints); a
version-1 or -2 client gets the joints and the polyline only. The HMD emulator draws the geoms
(as the S3 replay does), and its picture changes when the arm moves.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from chromium import ARGS, CHROMIUM, pixels, settled_shot, sync_playwright_api

from interfaces.hmd import HmdClient, HmdServer, RobotLink
from interfaces.hmd.protocol import decode_f32


@pytest.fixture(scope="module")
def chair_cell():
    import robot
    import workpieces

    wp = workpieces.get("chair")
    return wp, robot.build_cell(wp)


def _rotation(wxyz: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    w, x, y, z = wxyz
    return Rotation.from_quat([x, y, z, w]).as_matrix()


def test_the_robot_message_carries_the_mujoco_geoms_for_version_3_only(token, chair_cell):
    import mujoco

    import robot

    _, cell = chair_cell
    cell.reset()
    driver = robot.MujocoDriver(cell)
    driver.set_mode("hand_guiding")
    for _ in range(30):  # some steps of physics: not the home posture's zero state only
        driver.advance(driver.dt)
    geoms = robot.robot_geoms(cell.model)
    with HmdServer(token) as server:
        link = RobotLink(server, driver)
        with (
            HmdClient(server.url, token) as v3,
            HmdClient(server.url, token, version=2) as v2,
        ):
            assert v3.hello["version"] == 3 and v2.hello["version"] == 2
            link.publish()
            new = v3.wait_for("robot", timeout_s=10)
            old = v2.wait_for("robot", timeout_s=10)
        # a client connecting later gets the last state as its version has it
        with HmdClient(server.url, token, version=1) as v1:
            late = v1.wait_for("robot", timeout_s=10)
    for msg in (old, late):
        assert not {"geoms", "geom_position", "geom_wxyz"} & set(msg)
        assert msg["q"] == new["q"] and msg["links"] == new["links"]
    assert [g["name"] for g in new["geoms"]] == [g.name for g in geoms] and len(geoms) >= 10
    assert [g["shape"] for g in new["geoms"]] == [g.shape for g in geoms]
    # the poses are MuJoCo's own of the cell in this state (the driver steps cell.data)
    mujoco.mj_kinematics(cell.model, cell.data)
    ids = [g.id for g in geoms]
    pos = decode_f32(new["geom_position"], (len(ids), 3))
    wxyz = decode_f32(new["geom_wxyz"], (len(ids), 4))
    np.testing.assert_allclose(pos, cell.data.geom_xpos[ids], atol=1e-5)
    for j, g in enumerate(ids):
        np.testing.assert_allclose(
            _rotation(wxyz[j] / np.linalg.norm(wxyz[j])),
            cell.data.geom_xmat[g].reshape(3, 3),
            atol=1e-4,
        )


@pytest.mark.browser
@pytest.mark.slow
def test_the_emulator_draws_the_live_arm_s_geoms_and_the_picture_moves_with_it(
    chair_cell, robot_session, tmp_path
):
    import robot

    sync_api = sync_playwright_api()
    wp, cell = chair_cell
    cell.reset()
    driver = robot.MujocoDriver(cell)
    s = wp.sample_surface(0.02, seed=0)
    # the head 2.2 m off the arm's side, a little above: the whole arm and the chair in view
    links = driver.state().link_positions
    look = 0.5 * (links[0] + links[-1])
    reach = links[-1] - links[0]
    side = np.array([-reach[1], reach[0], 0.0]) / np.linalg.norm(reach[:2])
    eye = look + 2.2 * side + np.array([0.0, 0.0, 0.6])
    with robot_session(driver, s.points, (eye, look, (0, 0, 1))) as (server, _):
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            try:
                page = browser.new_page(viewport={"width": 1000, "height": 760})
                page.set_default_timeout(90_000)
                page.goto(server.page_url())
                page.wait_for_function(f"window.hmd && window.hmd.state.n === {len(s.points)}")
                page.wait_for_function("window.hmd.state.robotGeomsDrawn > 0")
                names = page.evaluate("window.hmd.state.robot.geoms.map((g) => g.name)")
                assert names == [g.name for g in robot.robot_geoms(cell.model)]
                box = page.locator("#view").bounding_box()
                clip = {k: box[k] for k in ("x", "y", "width", "height")}
                still = settled_shot(page, clip, path=str(tmp_path / "hmd_arm_still.png"))
                page.wait_for_timeout(500)
                before = pixels(page.screenshot(clip=clip))  # at rest: the same picture
                start = driver.state().tcp_position
                target = start + np.array([0.0, 0.15, 0.1])  # free air, away from the seat
                driver.set_mode("hand_guiding")
                driver.guide(target)
                t0 = time.monotonic()
                while np.linalg.norm(driver.state().tcp_position - target) > 0.01:
                    assert time.monotonic() - t0 < 30, "the arm did not follow"
                    page.wait_for_timeout(50)
                # the arm is there (within 1 cm): the page redraws with every robot message
                after = pixels(page.screenshot(clip=clip, path=str(tmp_path / "hmd_arm_moved.png")))
                assert page.evaluate("window.hmd.state.errors") == 0
            finally:
                browser.close()
    changed = int((np.abs(after - before).sum(axis=2) > 60).sum())
    unchanged = int((np.abs(before - still).sum(axis=2) > 60).sum())
    assert before.std() > 10 and changed > 1000, changed  # the picture moved with the arm
    assert unchanged < changed / 20, (unchanged, changed)  # and only because the arm moved
    # the arm is drawn in the geoms' own colours (the orange links), not as the v2 polyline
    links = {tuple(round(255 * c) for c in g.rgba[:3]) for g in robot.robot_geoms(cell.model)}
    assert any(int((np.abs(after - np.array(rgb)).max(axis=2) <= 8).sum()) > 200 for rgb in links)
