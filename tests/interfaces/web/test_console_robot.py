"""The experimenter console guides the live robot (issue 9 §4: "the participant (or the
experimenter) drags a handle in the page"): its own robot scene behind the console token, and a
real mouse drag of the handle in Chromium moving the arm and pressing the pad onto the seat."""

from __future__ import annotations

import io
import shutil
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import viser
import websockets.sync.client
from websockets.exceptions import InvalidStatus

import robot
import workpieces
from interfaces import get_condition
from interfaces.participant import ContactInput, View
from interfaces.web import BrowserParticipant, LiveRobot, Tokens, WebServer
from interfaces.web.auth import cookie_name
from interfaces.web.console import SessionConsole
from interfaces.web.robot_input import DRAW_THREAD
from workpieces.chair import seat_height

UP = np.array([0.0, 0.0, 1.0])


def _wait(cond, timeout, what):
    t0 = time.monotonic()
    while not cond():
        assert time.monotonic() - t0 < timeout, what
        time.sleep(0.02)


def test_the_console_scene_opens_only_with_the_console_token():
    import urllib.error
    import urllib.request

    first, second = WebServer(Tokens("P01")), WebServer(Tokens("P02"))
    try:
        base = f"http://127.0.0.1:{first.port}/console/scene/"
        for token in (
            None,
            "wrong-token-0123456789",
            first.tokens.participant,
            second.tokens.console,
        ):
            url = base if token is None else f"{base}?token={token}"
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(url, timeout=10)
            assert err.value.code == 403 and err.value.read() == b"forbidden"
        cookie = f"{cookie_name('console')}={first.tokens.console}"
        req = urllib.request.Request(base, headers={"Cookie": cookie})
        with urllib.request.urlopen(req, timeout=10) as resp:
            assert resp.status == 200 and len(resp.read()) > 100_000  # viser's client
        ws_url = f"ws://127.0.0.1:{first.port}/console/scene"
        sub = f"viser-v{viser.__version__}"
        for token in (None, first.tokens.participant, second.tokens.console):
            with pytest.raises(InvalidStatus) as err:
                websockets.sync.client.connect(
                    ws_url + (f"?token={token}" if token else ""), open_timeout=10
                ).close()
            assert err.value.response.status_code == 403
        first.console_scene.scene.add_icosphere("/probe", radius=0.01)
        with websockets.sync.client.connect(
            f"{ws_url}?token={first.tokens.console}", subprotocols=[sub], open_timeout=10
        ) as ws:
            assert ws.subprotocol == sub and ws.recv(timeout=10)  # relayed to the console's viser
    finally:
        first.stop()
        second.stop()


class _Store:
    """The console's store reader, reduced to what its state needs (no study layer here)."""

    def plan(self):
        import pandas as pd

        return pd.DataFrame({"participant": ["P01"], "position": [1], "condition": ["R-H"]})

    def sessions(self):
        import pandas as pd

        return pd.DataFrame({"participant": [], "condition": [], "state": []})

    def close(self):
        pass


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


@pytest.mark.browser
@pytest.mark.slow
def test_a_mouse_drag_in_the_console_moves_the_arm_and_a_press_adds_contacts(tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api")
    pytest.importorskip("PIL")
    from chromium import ARGS, CHROMIUM

    from interfaces.web.scene import client_camera

    if shutil.which(CHROMIUM) is None:
        pytest.fail(f"{CHROMIUM} missing: run SURFSTUDY_BROWSER=1 bash scripts/setup.sh")
    wp = workpieces.get("chair")
    cell = robot.build_cell(wp, target="seat_area")

    def make():
        cell.reset()
        return robot.MujocoDriver(cell)

    server = WebServer(Tokens("P01"))
    live = LiveRobot(server, make, world_mesh=wp.mesh()[:2])
    bp = BrowserParticipant(server, live_robot=live, poll_s=0.02)
    console = SessionConsole(server, tmp_path, "P01", bp, open_store=_Store, refresh_s=0.2)
    console.start()
    console.set_state("running")
    pool = ThreadPoolExecutor(1)
    # R-X: the participant sees nothing on the tablet; the experimenter guides from the console
    fut = pool.submit(bp.contacts, View("contacts", get_condition("R-X"), np.empty((0, 3))))
    try:
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page(viewport={"width": 900, "height": 900})
            page.goto(server.url("console"))
            page.wait_for_function("document.body.dataset.robot === '1'", timeout=60_000)
            cam = None
            for _ in range(300):  # the console scene's viser client reports its camera
                clients = server.console_scene.get_clients()
                try:
                    if clients and next(iter(clients.values())).camera.image_height > 0:
                        cam = next(iter(clients.values())).camera
                        break
                except AssertionError:
                    pass
                page.wait_for_timeout(100)
            assert cam is not None and live.active
            assert not server.tablet.get_clients()  # no participant page is open
            page.wait_for_timeout(2000)  # the gizmo and the arm are drawn
            frame = page.locator("#scene")
            box = frame.bounding_box()
            clip = {k: box[k] for k in ("x", "y", "width", "height")}
            before = _pixels(page.screenshot(clip=clip))
            c = client_camera(
                np.asarray(cam.position) + live.centre,
                cam.wxyz,
                cam.fov,
                cam.image_width,
                cam.image_height,
            )
            tcp = live.driver.state().tcp_position
            h0 = np.array(live._handles["console/handle"].position)
            # grab the gizmo's z arrow (9 cm up the handle) and pull it 10 cm down
            uv, _ = c.project(np.array([tcp + 0.09 * UP, tcp - 0.01 * UP]))
            sx, sy = box["width"] / cam.image_width, box["height"] / cam.image_height
            (x0, y0), (x1, y1) = ((box["x"] + u * sx, box["y"] + v * sy) for u, v in uv)
            for _ in range(3):  # on a loaded machine the gizmo may not be drawn yet: again
                page.mouse.move(x0, y0)
                page.mouse.down()
                for i in range(1, 6):
                    page.mouse.move(x0 + (x1 - x0) * i / 5, y0 + (y1 - y0) * i / 5)
                    page.wait_for_timeout(50)
                page.mouse.up()
                page.wait_for_timeout(500)
                moved = np.array(live._handles["console/handle"].position) - h0
                if np.linalg.norm(moved) > 0.01:
                    break
                page.wait_for_timeout(2000)
            tablet_handle = np.array(live._handles["handle"].position)
            # the arm follows (the hand walks at 0.1 m/s): the pad comes down onto the seat
            _wait(lambda: live.driver.state().tcp_position[2] < tcp[2] - 0.05, 20, "arm moves")
            act = fut.result(60)
            page.wait_for_timeout(500)
            png = page.screenshot(clip=clip, path=str(tmp_path / "console_drag.png"))
            after = _pixels(png)
            browser.close()
    finally:
        live.close()
        console.stop()
        pool.shutdown(wait=False, cancel_futures=True)
        server.stop()
    # viser fired the console handle's callback from the browser: straight down, ~10 cm
    assert np.abs(moved[:2]).max() < 1e-6 and -0.13 < moved[2] < -0.07, moved
    # the participant's handle follows the console's (one hand)
    np.testing.assert_allclose(tablet_handle, h0 + moved, atol=1e-6)
    # the picture of the arm changed where it moved (not a blank or frozen frame)
    assert before.std() > 10 and after.std() > 10
    assert (np.abs(after - before).sum(axis=2) > 60).sum() > 300
    assert isinstance(act, ContactInput) and act.source == "robot"
    assert act.meta["force_min_n"] > 3.0
    pts = act.points
    heights = pts[:, 2] - seat_height(pts[:, 0], pts[:, 1])
    assert heights.min() > -0.005 and heights.max() < 0.01
    assert np.linalg.norm(pts[:, :2] - tcp[:2], axis=1).max() < 0.02  # under the pad
    assert not [t for t in threading.enumerate() if t.name in ("MujocoDriver", DRAW_THREAD)]
