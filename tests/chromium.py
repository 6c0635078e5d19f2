"""Debian's Chromium for the browser tests, started as this machine allows (no sandbox as root,
no GPU, no background networking: the network is closed and Chromium would keep retrying),
and what every browser test does with a page: wait for its viser client's camera, find where
world points appear on the page's scene canvas, drag the mouse, read screenshots."""

from __future__ import annotations

import io
import shutil
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

CHROMIUM = "/usr/bin/chromium"
ARGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]

#: Chromium's WebGL on Mesa's llvmpipe (a multi-threaded LLVM software rasteriser) instead of
#: SwiftShader: the same machine without a GPU, another software renderer (the benchmarks'
#: ``--llvmpipe``)
LLVMPIPE = [a for a in ARGS if a != "--disable-gpu"] + [
    "--use-gl=angle",
    "--use-angle=gl-egl",
    "--ignore-gpu-blocklist",
]


def sync_playwright_api() -> Any:
    """Playwright's sync API (the test is skipped without Playwright; it fails without
    Chromium, which the set-up installs)."""
    sync_api = pytest.importorskip("playwright.sync_api")
    if shutil.which(CHROMIUM) is None:
        pytest.fail(f"{CHROMIUM} missing: run SURFSTUDY_BROWSER=1 bash scripts/setup.sh")
    return sync_api


def viser_camera(viser_server: Any, timeout: float = 30.0) -> Any:
    """The camera of the first client of ``viser_server`` once the page has reported one
    (viser raises AssertionError on a camera before its first message)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        for client in list(viser_server.get_clients().values()):
            try:
                if client.camera.image_height > 0:
                    return client.camera
            except AssertionError:  # no camera message yet
                pass
        time.sleep(0.05)
    raise AssertionError(f"no page connected its scene with a camera within {timeout} s")


def page_xy(
    page: Any, camera: Any, centre: Any, world: Any, *, selector: str = "#scene"
) -> np.ndarray:
    """Page coordinates (k, 2) where world points (k, 3) appear on the page's scene canvas.

    ``camera``: the viser client's camera (scene frame = world - ``centre``). The canvas's
    size is the page's own, now: the server's copy of the camera's image size lags a resize
    (the toolbar of a step), and projecting with it clicked beside the point."""
    from interfaces.web.scene import client_camera

    box = page.locator(selector).bounding_box()
    cam = client_camera(
        np.asarray(camera.position) + np.asarray(centre, dtype=float),
        camera.wxyz,
        camera.fov,
        box["width"],
        box["height"],
    )
    uv, _ = cam.project(np.asarray(world, dtype=float).reshape(-1, 3))
    return uv + np.array([box["x"], box["y"]])


def drag(page: Any, start: Any, end: Any, *, steps: int = 10, pause_ms: int = 40) -> None:
    """Press at ``start``, move in ``steps`` even steps to ``end``, release (page pixels)."""
    (x0, y0), (x1, y1) = start, end
    page.mouse.move(x0, y0)
    page.mouse.down()
    for i in range(1, steps + 1):
        page.mouse.move(x0 + (x1 - x0) * i / steps, y0 + (y1 - y0) * i / steps)
        page.wait_for_timeout(pause_ms)
    page.mouse.up()


def drag_until(
    page: Any,
    start: Any,
    end: Any,
    done: Callable[[], bool],
    *,
    tries: int = 3,
    wait_s: float = 5.0,
    steps: int = 10,
) -> bool:
    """`drag` until ``done()`` (checked every 50 ms for ``wait_s`` after each release): on a
    loaded machine the grabbed gizmo may not be drawn yet when the first drag starts. Once
    done, 0.3 s more for the drag's last updates still on their way to the server."""
    for _ in range(tries):
        drag(page, start, end, steps=steps)
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:
            if done():
                time.sleep(0.3)
                return True
            time.sleep(0.05)
    return bool(done())


def pixels(png: bytes) -> np.ndarray:
    """A screenshot (PNG bytes) as an (H, W, 3) int array."""
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def settled_shot(
    page: Any, clip: dict[str, float], *, timeout: float = 30.0, **kw: Any
) -> np.ndarray:
    """A screenshot of ``clip`` once two in a row 0.3 s apart agree and it is not blank (the
    page has drawn what it was sent); after ``timeout`` s the last one (a page that keeps
    changing is for the test's own asserts to catch). ``kw`` go to ``page.screenshot``."""
    last, t0 = pixels(page.screenshot(clip=clip, **kw)), time.monotonic()
    while time.monotonic() - t0 < timeout:
        page.wait_for_timeout(300)
        now = pixels(page.screenshot(clip=clip, **kw))
        if (np.abs(now - last).sum(axis=2) > 60).sum() == 0 and now.std() > 10:
            return now
        last = now
    return last


def clip_of(page: Any, selector: str = "#scene") -> dict[str, float]:
    """The screenshot clip of an element (its bounding box now)."""
    box = page.locator(selector).bounding_box()
    return {k: box[k] for k in ("x", "y", "width", "height")}
