"""The HMD emulator page in headless Chromium: it renders the cloud through the 43 x 29 deg
head camera, a click is an air tap that adds the tapped point, the inlier highlight appears,
and a shift-drag crops the surface through the page's own camera."""

from __future__ import annotations

import io
import shutil

import numpy as np
import pytest
from chromium import ARGS, CHROMIUM

import segmentation


def _pixels(page) -> np.ndarray:
    from PIL import Image

    png = page.locator("#view").screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _green(img: np.ndarray) -> int:  # inlier colour #2ee66b
    return int(((img[..., 1] > 180) & (img[..., 0] < 90) & (img[..., 2] < 150)).sum())


def _yellow(img: np.ndarray) -> int:  # surface rgba(255, 220, 0, 0.35) over black or points
    return int(((img[..., 0] > 80) & (img[..., 1] > 70) & (img[..., 2] < 40)).sum())


def _camera(page) -> segmentation.PinholeCamera:
    c = page.evaluate("window.hmd.camera()")
    return segmentation.PinholeCamera(
        np.array(c["K"]), np.array(c["T_world_camera"]), c["width"], c["height"]
    )


@pytest.mark.browser
def test_the_emulator_renders_taps_points_highlights_inliers_and_crops(hh_session, tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api")
    pytest.importorskip("PIL")
    if shutil.which(CHROMIUM) is None:
        pytest.fail(f"{CHROMIUM} missing: run SURFSTUDY_BROWSER=1 bash scripts/setup.sh")
    server, task = hh_session.server, hh_session.task
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            requests: list[str] = []
            page.on("request", lambda r: requests.append(r.url))
            page.goto(server.page_url())
            page.wait_for_function("window.hmd && window.hmd.state.n === 1000")
            # only the bridge itself is asked for anything (no CDN: the lab has no network)
            assert all(u.startswith(f"http://127.0.0.1:{server.port}/") for u in requests)
            cam = _camera(page)
            # the 43 x 29 deg field of view: fx from the width, the height from fx
            assert cam.width == 860
            assert cam.intrinsics[0, 0] == pytest.approx(430 / np.tan(np.radians(21.5)))
            assert cam.height == round(2 * cam.intrinsics[0, 0] * np.tan(np.radians(14.5)))
            page.wait_for_function("window.hmd.state.frames > 1")
            before = _pixels(page)
            page.locator("#view").screenshot(path=str(tmp_path / "hmd_cloud.png"))
            assert (before.sum(axis=2) > 150).sum() > 500  # grey cloud points, not blank
            assert _green(before) == 0
            # air taps at the pixels where three known table points appear (projected in
            # Python with the page's camera): each adds that very point
            cloud = server.cloud_points
            uv, depth = cam.project(cloud)
            on_table = np.flatnonzero(
                (cloud[:, 2] == 0.0)
                & (depth > 0)
                & (uv[:, 0] > 40)
                & (uv[:, 0] < cam.width - 40)
                & (uv[:, 1] > 40)
                & (uv[:, 1] < cam.height - 40)
            )
            assert len(on_table) > 100
            box = page.locator("#view").bounding_box()
            # three table points far from a line (collinear taps would fit a line, not the table)
            spots = np.array([[-0.15, -0.15], [0.15, -0.15], [0.0, 0.15]])
            chosen = on_table[
                [int(np.argmin(np.linalg.norm(cloud[on_table, :2] - s, axis=1))) for s in spots]
            ]
            for k, i in enumerate(chosen):
                page.mouse.click(box["x"] + uv[i, 0], box["y"] + uv[i, 1])
                page.wait_for_function(f"window.hmd.state.contacts.length === {k + 1}")
            np.testing.assert_allclose(task.contact_points, cloud[chosen], atol=1e-9)
            assert task.segmentation.model == "plane"
            page.wait_for_function("window.hmd.state.inliers !== null")
            page.wait_for_function("window.hmd.state.frames > 0")
            page.wait_for_timeout(100)
            after = _pixels(page)
            page.locator("#view").screenshot(path=str(tmp_path / "hmd_inliers.png"))
            assert _green(after) > 200  # the table's inliers are highlighted now
            # next: the surface; a shift-drag over the left half crops it with the page's camera
            page.click("#next")
            page.wait_for_function("window.hmd.state.mesh !== null")
            page.wait_for_timeout(100)
            assert _yellow(_pixels(page)) > 1000
            n0 = len(task.cropped.triangles)
            x0, y0 = box["x"] + 5, box["y"] + 5
            page.keyboard.down("Shift")
            page.mouse.move(x0, y0)
            page.mouse.down()
            page.mouse.move(x0 + cam.width / 2, y0 + cam.height - 10, steps=5)
            page.mouse.up()
            page.keyboard.up("Shift")
            page.wait_for_function("window.hmd.state.acks === 5")
            edit = task.edits[0]
            np.testing.assert_allclose(edit.camera.T_world_camera, cam.T_world_camera, atol=1e-9)
            assert edit.screen_rect == pytest.approx(
                (5.0, 5.0, 5.0 + cam.width / 2, cam.height - 5.0), abs=1.0
            )
            kept = task.cropped
            assert len(kept.triangles) < n0
            uv_kept, _ = cam.project(kept.vertices)
            inside = (
                (uv_kept[:, 0] >= edit.screen_rect[0])
                & (uv_kept[:, 0] <= edit.screen_rect[2])
                & (uv_kept[:, 1] >= edit.screen_rect[1])
                & (uv_kept[:, 1] <= edit.screen_rect[3])
            )
            assert not inside[np.unique(kept.triangles)].any()
            page.locator("#view").screenshot(path=str(tmp_path / "hmd_cropped.png"))
            assert page.evaluate("window.hmd.state.errors") == 0
        finally:
            browser.close()


def _orange(img: np.ndarray) -> int:  # the arm #ff9d2e
    return int(
        ((img[..., 0] > 200) & (img[..., 1] > 120) & (img[..., 1] < 190) & (img[..., 2] < 90)).sum()
    )


@pytest.mark.browser
def test_ctrl_dragging_in_the_emulator_guides_the_arm_onto_the_seat(robot_session, tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api")
    pytest.importorskip("PIL")
    if shutil.which(CHROMIUM) is None:
        pytest.fail(f"{CHROMIUM} missing: run SURFSTUDY_BROWSER=1 bash scripts/setup.sh")
    import robot
    import workpieces
    from workpieces.chair import seat_height

    wp = workpieces.get("chair")
    cell = robot.build_cell(wp)
    driver = robot.MujocoDriver(cell)
    s = wp.sample_surface(0.01, seed=0)
    vp = wp.viewpoints[0]
    with robot_session(driver, s.points, (vp.eye, vp.target, vp.up)) as (server, link):
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            try:
                page = browser.new_page(viewport={"width": 1280, "height": 800})
                page.goto(server.page_url())
                page.wait_for_function(f"window.hmd && window.hmd.state.n === {len(s.points)}")
                page.wait_for_function("window.hmd.state.robot !== null")
                page.wait_for_timeout(200)
                assert _orange(_pixels(page)) > 100  # the arm, drawn from the MuJoCo state
                cam = _camera(page)
                i = int(np.argmin(np.linalg.norm(s.points - [0.1, 0.0, 0.2], axis=1)))
                uv, _ = cam.project(s.points[i : i + 1])
                u, v = uv[0]
                box = page.locator("#view").bounding_box()
                page.keyboard.down("Control")
                page.mouse.move(box["x"] + u, box["y"] + v)
                page.mouse.down()
                page.wait_for_timeout(3000)  # the hand brings the pad down and presses 10 N
                page.locator("#view").screenshot(path=str(tmp_path / "hmd_guiding.png"))
                page.mouse.up()
                page.keyboard.up("Control")
                page.wait_for_function("window.hmd.state.acks >= 2")
                assert page.evaluate("window.hmd.state.errors") == 0
            finally:
                browser.close()
    pts = link.take_contacts()
    assert len(pts) > 10
    assert np.abs(pts[:, :2] - s.points[i, :2]).max() < 0.02
    assert np.abs(pts[:, 2] - seat_height(pts[:, 0], pts[:, 1])).max() < 0.01
    assert 0.3 < driver.real_time_factor <= 1.01  # real time, unless the machine is swamped
