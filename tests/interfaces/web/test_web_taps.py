"""Taps taken by the scene page's own listener (static/scene_taps.js), not through viser's click.

The page sends where the tap was (normalised canvas position) over its /api socket; the server
picks along the ray of that pixel of the client's camera (`scene.pixel_ray`). viser's client
never sees a tap (no render starts on it) and still gets every drag (orbit) replayed.
"""

from __future__ import annotations

import math
import time
from types import SimpleNamespace

import numpy as np
import pytest
from chromium import ARGS, CHROMIUM, page_xy, sync_playwright_api, viser_camera
from web_sessions import Calls
from web_sessions import wait_step as _wait_step

from interfaces import get_condition
from interfaces.participant import View, look_at_camera
from interfaces.web import BrowserParticipant, Tokens, WebServer
from interfaces.web.scene import client_camera, pick_point, pixel_ray, quaternion_from_matrix

TT = get_condition("T-T")
# a 31 x 31 grid, 1 cm apart, on the table top z = 0
_g = np.mgrid[-0.15:0.1501:0.01, -0.15:0.1501:0.01].reshape(2, -1).T
GRID = np.c_[_g, np.zeros(len(_g))]
CAMERA = look_at_camera((0.0, -0.3, 0.4), (0.0, 0.0, 0.0), fov_deg=(69.0, 54.0), width=640)


# ------------------------------------------------------------------ geometry, no browser
def test_the_pixel_ray_projects_back_onto_its_pixel_and_the_centre_ray_is_the_view_axis():
    R = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])  # looking down -z
    cam = client_camera((0.1, -0.2, 1.0), quaternion_from_matrix(R), math.radians(50), 800, 600)
    o, d = pixel_ray(cam, 400.0, 300.0)
    np.testing.assert_allclose(o, [0.1, -0.2, 1.0])
    np.testing.assert_allclose(d, [0.0, 0.0, -1.0], atol=1e-12)
    rng = np.random.default_rng(3)
    for u, v in rng.uniform([0, 0], [800, 600], size=(20, 2)):
        o, d = pixel_ray(cam, u, v)
        assert np.linalg.norm(d) == pytest.approx(1.0)
        uv, depth = cam.project((o + rng.uniform(0.2, 3.0) * d)[None, :])
        np.testing.assert_allclose(uv[0], [u, v], atol=1e-6)
        assert depth[0] > 0
    with pytest.raises(ValueError, match="finite"):
        pixel_ray(cam, float("nan"), 3.0)


@pytest.fixture
def served(make_session):
    s = make_session(poll_s=0.02)
    return s.server, s.bp, s.pool


def _fake_camera(bp):
    """A viser camera handle (scene frame = world - cloud mean) looking down at the grid."""
    R = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])
    return SimpleNamespace(
        position=np.array([0.0, 0.0, 0.5]) - GRID.mean(axis=0),
        wxyz=quaternion_from_matrix(R),
        fov=math.radians(60),
        image_width=800,
        image_height=600,
    )


def test_a_page_tap_is_picked_along_its_pixel_ray_of_the_client_camera(served, monkeypatch):
    server, bp, pool = served
    fut = pool.submit(bp.contacts, View("contacts", TT, np.empty((0, 3)), object_points=GRID))
    _wait_step(bp, "contacts")
    assert bp.page["taps"] is True
    fake = _fake_camera(bp)
    monkeypatch.setattr(bp, "_tablet_camera", lambda: fake)
    # where GRID[100] appears in that camera (world = scene + centre)
    cam = client_camera(fake.position + bp._centre, fake.wxyz, fake.fov, 800, 600)
    uv, _ = cam.project(GRID[100][None, :] + [0.002, 0.0, 0.0])
    msg = {"type": "tap", "u": uv[0, 0] / 800, "v": uv[0, 1] / 600, "seq": bp.page["seq"]}
    assert bp._check(msg) is None
    server.participant_actions.put(msg)
    got = fut.result(5)
    assert got.source == "tablet"
    np.testing.assert_allclose(got.points, GRID[None, 100])
    assert got.meta == {"screen_u": msg["u"], "screen_v": msg["v"]}
    # the canvas as the page reports it (here half as wide: the camera's image size is stale)
    # decides the aspect; the same point sits at another normalised position then
    fut = pool.submit(bp.contacts, View("contacts", TT, GRID[100:101], object_points=GRID))
    t0 = time.monotonic()
    while bp.page["seq"] == msg["seq"]:
        assert time.monotonic() - t0 < 5
        time.sleep(0.01)
    narrow = client_camera(fake.position + bp._centre, fake.wxyz, fake.fov, 400, 600)
    uv, _ = narrow.project(GRID[200][None, :])
    tap = {"type": "tap", "u": uv[0, 0] / 400, "v": uv[0, 1] / 600, "w": 400, "h": 600}
    tap["seq"] = bp.page["seq"]
    assert bp._check(tap) is None
    server.participant_actions.put(tap)
    np.testing.assert_allclose(fut.result(5).points, GRID[None, 200])


def test_bad_or_untimely_page_taps_are_refused_with_the_reason(served):
    _, bp, pool = served
    assert "not input" in bp._check({"type": "tap", "u": 0.5, "v": 0.5, "seq": bp.page["seq"]})
    # robot input: taps are no input
    robot = View("contacts", get_condition("R-T"), np.empty((0, 3)), object_points=GRID)
    pool.submit(bp.contacts, robot)
    _wait_step(bp, "contacts")
    assert bp.page["taps"] is False
    assert "not input" in bp._check({"type": "tap", "u": 0.5, "v": 0.5, "seq": bp.page["seq"]})
    bp.abort("test")
    time.sleep(0.1)
    pool.submit(bp.contacts, View("contacts", TT, np.empty((0, 3)), object_points=GRID))
    t0 = time.monotonic()
    while not bp.page.get("taps"):
        assert time.monotonic() - t0 < 5
        time.sleep(0.01)
    seq = bp.page["seq"]
    for bad, what in [
        ({"u": 1.2, "v": 0.5}, "u in [0, 1]"),
        ({"u": 0.5, "v": -0.1}, "v in [0, 1]"),
        ({"u": True, "v": 0.5}, "u in [0, 1]"),
        ({"u": "0.5", "v": 0.5}, "u in [0, 1]"),
        ({"v": 0.5}, "u in [0, 1]"),
        ({"u": float("nan"), "v": 0.5}, "u in [0, 1]"),
        ({"u": 0.5, "v": 0.5, "w": 0, "h": 600}, "canvas w"),
        ({"u": 0.5, "v": 0.5, "w": 800, "h": "600"}, "canvas h"),
    ]:
        assert what in bp._check({"type": "tap", "seq": seq, **bad}), bad
    assert "out of date" in bp._check({"type": "tap", "u": 0.5, "v": 0.5, "seq": seq - 1})
    assert "out of date" in bp._check({"type": "tap", "u": 0.5, "v": 0.5, "seq": seq + 1})
    assert "out of date" in bp._check({"type": "tap", "u": 0.5, "v": 0.5, "seq": "1"})
    # a tap sent from the previous page of the same contact step (before the page had the
    # state the first tap caused) is still a tap of this step; one from an earlier step is not
    bp.abort("test")
    time.sleep(0.1)
    bp._publish("wait", message="between steps")
    bp._publish("scene", step="contacts", taps=True)
    first = bp.page["seq"]
    bp._publish("scene", step="contacts", taps=True)  # the runner's next contacts(view)
    assert bp._check({"type": "tap", "u": 0.5, "v": 0.5, "seq": first}) is None
    bp._publish("wait", message="between steps")
    bp._publish("scene", step="contacts", taps=True)
    assert "out of date" in bp._check({"type": "tap", "u": 0.5, "v": 0.5, "seq": first})


# ------------------------------------------------------------------ in Chromium
@pytest.fixture(scope="module")
def browser_session():
    sync_api = sync_playwright_api()
    server = WebServer(Tokens("P02"))
    bp = BrowserParticipant(server, point_size_m=0.006, seed=0)
    pool = Calls()
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page(viewport={"width": 800, "height": 600})
        page.goto(server.url())
        yield server, bp, pool, page
        browser.close()
    try:
        pool.end(bp)  # a call a failed test left waiting
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
        server.stop()


def _camera(server, timeout=30.0):
    return viser_camera(server.tablet, timeout)


def _page_xy(page, server, world):
    x, y = page_xy(page, _camera(server), GRID.mean(axis=0), world)[0]
    return float(x), float(y)


@pytest.mark.browser
@pytest.mark.slow
def test_in_chromium_a_tap_skips_viser_and_a_drag_still_orbits(browser_session):
    server, bp, pool, page = browser_session
    viser_clicks: list = []
    record = viser_clicks.append
    server.tablet.scene.on_click()(record)  # viser's click path, watched
    view = View("contacts", TT, np.empty((0, 3)), object_points=GRID, camera=CAMERA)
    fut = pool.submit(bp.contacts, view)
    page.wait_for_function("document.body.dataset.step === 'contacts'", timeout=30_000)
    _camera(server)
    # the page's own /api socket is open (scene_taps.js), then the first software frames
    scene = page.locator("#scene").element_handle().content_frame()  # the scene's iframe
    assert scene is not None
    scene.wait_for_function("document.documentElement.dataset.tapSocket === 'open'", timeout=30_000)
    page.wait_for_timeout(500)
    target = GRID[15 * 31 + 10]
    page.mouse.click(*_page_xy(page, server, target))
    np.testing.assert_allclose(fut.result(20).points, target[None, :])
    assert viser_clicks == []  # the tap never reached viser's client
    # a drag is viser's: the camera orbits, no contact is added
    fut = pool.submit(
        bp.contacts, View("contacts", TT, target[None, :], object_points=GRID, camera=CAMERA)
    )
    page.wait_for_function("document.querySelector('#btn-done') !== null", timeout=30_000)
    before = np.array(_camera(server).position)
    box = page.locator("#scene").bounding_box()
    x0, y0 = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x0, y0)
    page.mouse.down()
    for k in range(1, 7):  # 60 px: a small orbit, the grid stays in view
        page.mouse.move(x0 + 10 * k, y0, steps=1)
        page.wait_for_timeout(30)
    page.mouse.up()
    deadline = time.monotonic() + 20
    while np.linalg.norm(np.array(_camera(server).position) - before) < 1e-3:
        assert time.monotonic() < deadline, "the drag did not orbit the camera"
        time.sleep(0.1)
    # the camera settles (damping, a few software frames) and its last state arrives
    last = np.array(_camera(server).position)
    while True:
        page.wait_for_timeout(700)
        now = np.array(_camera(server).position)
        if np.linalg.norm(now - last) < 1e-6:
            break
        assert time.monotonic() < deadline + 20, "the camera did not settle"
        last = now
    assert not fut.done()
    # the next tap is picked with the orbited camera
    # the next tap is picked with the orbited camera: the point viser's click ray through that
    # pixel would pick (seen obliquely, the front-most-surface rule may take a neighbour)
    other = GRID[17 * 31 + 18]
    x, y = _page_xy(page, server, other)
    cam = _camera(server)
    box = page.locator("#scene").bounding_box()
    camera = client_camera(cam.position, cam.wxyz, cam.fov, cam.image_width, cam.image_height)
    o, d = pixel_ray(
        camera,
        (x - box["x"]) / box["width"] * cam.image_width,
        (y - box["y"]) / box["height"] * cam.image_height,
    )
    k = pick_point(GRID - GRID.mean(axis=0), o, d, fov_rad=cam.fov, image_height=cam.image_height)
    assert k is not None and np.linalg.norm(GRID[k] - other) <= 0.015
    page.mouse.click(x, y)
    np.testing.assert_allclose(fut.result(20).points, GRID[None, k])
    assert viser_clicks == []
    server.tablet.scene.remove_click_callback(record)
