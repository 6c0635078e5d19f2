"""The browser benchmarks' shared page timing (benchmarks/web_timing.py).

The init script is run in headless Chromium on a page whose Worker posts batches shaped like
viser's (``{type: "message_batch", messages: [...]}`` with typed arrays): only batches of at
least ``big_bytes`` reach the caller's JavaScript, with their buffer's byte size.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from chromium import ARGS, CHROMIUM, sync_playwright_api

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "web_timing.py"
_spec = importlib.util.spec_from_file_location("web_timing", _PATH)
assert _spec is not None and _spec.loader is not None
web_timing = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(web_timing)

#: a worker that posts, on each message, batches whose typed arrays view buffers of the bytes
#: asked for (nested as viser's messages are), and a batch of another type
_WORKER = """
onmessage = (ev) => {
  for (const n of ev.data) {
    postMessage({ type: "message_batch", messages: [{ props: { colors: new Uint8Array(n) } }] });
  }
  postMessage({ type: "other", messages: [new Uint8Array(1 << 20)] });
  postMessage({ type: "message_batch", messages: [] });
  postMessage("done");
};
"""


@pytest.mark.browser
def test_only_batches_of_the_big_size_reach_the_callback() -> None:
    sync_api = sync_playwright_api()
    script = web_timing.init_script(
        2_500,
        "requestAnimationFrame(() => requestAnimationFrame(() => window.__big.push([t, now(), n])));",
        prelude="window.__prelude = true;",
    )
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page()
            page.add_init_script(script)
            page.goto("about:blank")
            assert page.evaluate("window.__prelude") is True
            page.evaluate(
                """(src) => new Promise((done) => {
                  const w = new Worker(URL.createObjectURL(new Blob([src])));
                  w.addEventListener("message", (ev) => { if (ev.data === "done") done(); });
                  w.postMessage([100, 2499, 2500, 300000]);
                })""",
                _WORKER,
            )
            page.wait_for_function("window.__big.length >= 2", timeout=10_000)
            page.wait_for_timeout(200)  # nothing else may arrive
            big = page.evaluate("window.__big")
            assert isinstance(page.evaluate("window.__long"), list)
        finally:
            browser.close()
    assert [b[2] for b in big] == [2500, 300000]
    for arrived, visible, _ in big:  # wall-clock ms, the painted frame after the arrival
        assert 1e12 < arrived <= visible < arrived + 10_000


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(ValueError, match="big_bytes must be a positive"):
        web_timing.init_script(0, "window.__big.push(n);")
    with pytest.raises(ValueError, match="on_batch must be JavaScript"):
        web_timing.init_script(10, "  ")
    with pytest.raises(ValueError, match="n must be at least 1"):
        web_timing.grid_cloud(0)


def test_grid_cloud_is_the_square_grid() -> None:
    pts = web_timing.grid_cloud(10)  # a 4 x 4 grid over 0.3 m, its first 10 points
    axis = np.linspace(-0.15, 0.15, 4)
    expected = np.array([[x, y, 0.0] for x in axis for y in axis])[:10]
    np.testing.assert_allclose(pts, expected, atol=1e-15)
    assert web_timing.grid_cloud(10, np.float32).dtype == np.float32
