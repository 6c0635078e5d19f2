"""The experimenter console guides the live robot (issue 9 §4: "the participant (or the
experimenter) drags a handle in the page"): its own robot scene behind the console token, and a
real mouse drag of the handle in Chromium moving the arm and pressing the pad onto the seat."""

from __future__ import annotations

import numpy as np
import pytest
import viser
import websockets.sync.client
from chromium import (
    ARGS,
    CHROMIUM,
    clip_of,
    drag_until,
    page_xy,
    pixels,
    sync_playwright_api,
    viser_camera,
)
from web_sessions import UP, assert_pressed_on_seat, live_threads, wait_until
from websockets.exceptions import InvalidStatus

from interfaces import get_condition
from interfaces.participant import View
from interfaces.web import Tokens, WebServer
from interfaces.web.auth import cookie_name
from interfaces.web.console import SessionConsole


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


@pytest.mark.browser
@pytest.mark.slow
def test_a_mouse_drag_in_the_console_moves_the_arm_and_a_press_adds_contacts(tmp_path, make_live):
    pytest.importorskip("PIL")

    sync_api = sync_playwright_api()
    session = make_live()
    server, live, bp = session.server, session.live, session.bp
    console = SessionConsole(server, tmp_path, "P01", bp, open_store=_Store, refresh_s=0.2)
    console.start()
    session.extras.append(console.stop)
    console.set_state("running")
    # R-X: the participant sees nothing on the tablet; the experimenter guides from the console
    fut = session.pool.submit(bp.contacts, View("contacts", get_condition("R-X"), np.empty((0, 3))))
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page(viewport={"width": 900, "height": 900})
        page.set_default_timeout(90_000)
        page.goto(server.url("console"))
        page.wait_for_function("document.body.dataset.robot === '1'", timeout=60_000)
        cam = viser_camera(server.console_scene)  # the console scene's viser client
        assert live.active
        assert not server.tablet.get_clients()  # no participant page is open
        clip = clip_of(page)
        # the page answers Playwright once its first frames (the arm among them) are drawn
        before = pixels(page.screenshot(clip=clip))
        tcp = live.driver.state().tcp_position
        h0 = np.array(live._handles["console/handle"].position)

        def moved() -> np.ndarray:
            return np.array(live._handles["console/handle"].position) - h0

        # grab the gizmo's z arrow (9 cm up the handle) and pull it 10 cm down
        start, end = page_xy(page, cam, live.centre, [tcp + 0.09 * UP, tcp - 0.01 * UP])
        drag_until(page, start, end, lambda: np.linalg.norm(moved()) > 0.01, steps=5)
        moved_by = moved()
        tablet_handle = np.array(live._handles["handle"].position)
        # the arm follows (the hand walks at 0.1 m/s): the pad comes down onto the seat
        wait_until(lambda: live.driver.state().tcp_position[2] < tcp[2] - 0.05, 20, "arm moves")
        act = fut.result(60)
        page.wait_for_timeout(500)
        after = pixels(page.screenshot(clip=clip, path=str(tmp_path / "console_drag.png")))
        browser.close()
    session.close()
    # viser fired the console handle's callback from the browser: straight down, ~10 cm
    assert np.abs(moved_by[:2]).max() < 1e-6 and -0.13 < moved_by[2] < -0.07, moved_by
    # the participant's handle follows the console's (one hand)
    np.testing.assert_allclose(tablet_handle, h0 + moved_by, atol=1e-6)
    # the picture of the arm changed where it moved (not a blank or frozen frame)
    assert before.std() > 10 and after.std() > 10
    assert (np.abs(after - before).sum(axis=2) > 60).sum() > 300
    assert_pressed_on_seat(act, tcp)
    assert live_threads() == []
