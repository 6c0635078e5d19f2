"""The tablet scene's render settings (static/scene_render.js): no multisampled canvas.

viser's client asks for an antialiased WebGL canvas (4 samples); without a GPU that costs more
than half of a frame of the 100k-point cloud (docs/perf/WEB.md). The tablet's scene page makes
its context without it; the projector's and the console's scene pages are left as viser has them.
"""

from __future__ import annotations

import shutil
import time
import urllib.request

import numpy as np
import pytest
from chromium import ARGS, CHROMIUM

from interfaces.web import Tokens, WebServer
from interfaces.web.server import SCENE_RENDER

# the scene canvas's WebGL context as the page made it: [antialias, samples, the page's settings]
CONTEXT = (
    "(() => { const c = [...document.querySelectorAll('canvas')]"
    ".sort((a, b) => b.width * b.height - a.width * a.height)[0];"
    " const g = c && c.width > 0 ? c.getContext('webgl2') : null;"
    " return g ? [g.getContextAttributes().antialias, g.getParameter(g.SAMPLES),"
    " window.__surfstudyRender || null] : null; })()"
)


@pytest.fixture(scope="module")
def server():
    srv = WebServer(Tokens("P03"))
    yield srv
    srv.stop()


def _get(url: str) -> bytes:
    with urllib.request.urlopen(url, timeout=10) as resp:
        return resp.read()


def test_only_the_tablet_scene_page_is_served_with_the_render_settings(server):
    scene = _get(server.url(path="/scene/"))
    head = scene[: scene.index(b"</head>")]
    assert SCENE_RENDER in head  # in the head: it runs before viser's (deferred) module script
    assert b"antialias: false" in SCENE_RENDER
    assert SCENE_RENDER not in _get(server.url(path="/projector/"))
    assert SCENE_RENDER not in _get(server.url("console", path="/console/scene/"))


def _context(page, timeout_s: float = 60.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        got = page.evaluate(CONTEXT)
        if got is not None:
            return got
        page.wait_for_timeout(200)
    raise AssertionError("the page made no WebGL canvas")


@pytest.mark.browser
def test_in_chromium_the_tablet_canvas_is_not_multisampled_and_viser_s_own_page_is(server):
    sync_api = pytest.importorskip("playwright.sync_api")
    if shutil.which(CHROMIUM) is None:
        pytest.fail(f"{CHROMIUM} missing: run SURFSTUDY_BROWSER=1 bash scripts/setup.sh")
    pts = np.random.default_rng(0).uniform(-0.1, 0.1, size=(500, 3)).astype(np.float32)
    probe = server.tablet.scene.add_point_cloud("/probe", pts, (150, 150, 150), point_size=0.004)
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": 640, "height": 480})
            page.goto(server.url(path="/scene/"))  # the tablet's scene page, through the front
            antialias, samples, settings = _context(page)
            assert (antialias, samples) == (False, 0)
            assert settings == {"antialias": False}
            # the same viser client served as viser serves it: multisampled (the control that
            # shows the check above can fail)
            page.goto(f"http://127.0.0.1:{server.tablet.get_port()}/")
            antialias, samples, settings = _context(page)
            assert antialias is True and samples > 0 and settings is None
        finally:
            browser.close()
    probe.remove()
