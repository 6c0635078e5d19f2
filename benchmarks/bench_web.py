"""Tap -> updated highlight visible in the browser, at 100k points (issue 9 section 9).

Measured in headless Chromium (software WebGL: SwiftShader on this machine's shared cores),
against a server on a free port, all through the authenticated front:

* **tap chain**: the browser's pointer-down in the scene -> the scene page's own tap listener
  (interfaces/web/static/scene_taps.js) sends the tap's canvas position over /api at
  pointer-up (viser's client never sees the tap, so no render starts on it; ``--viser-click``:
  the earlier path, through viser's click message) -> server-side pick in the 100k displayed
  points along that pixel's ray of the client's camera -> `BrowserParticipant.contacts`
  returns -> the benchmark's stand-in runner computes the new inlier mask (points within
  5-7 cm of the contacts: constant work, so the front-end is measured, not RANSAC;
  segmentation speed is benchmarks/bench_segmentation.py) -> the next `contacts(view)`
  recolours the cloud (100k colours) and redraws the contacts -> the colour message arrives
  in the browser -> the frame that draws it is visible;
* **viser alone**: the server sets the same cloud's colours (`handle.colors = ...`, the same
  100k uint8-colour update the tap causes) directly, timed from that call to the same visible
  frame. Both go through the authenticating front (one more local websocket hop each).

Taps and pushes alternate (tap, 300 ms, push, 300 ms, ...), so both sides see the same load.
The benchmark also reports until when the page's main thread is busy after the tap (the long
task a tap starts: with viser's click, the frame its camera controls start, 200-400 ms of
software WebGL at 100k points, which the colour batch has to wait for; with the page's own
listener, none).

Times are wall-clock (browser `performance.timeOrigin + performance.now()`, Python
`time.time()`, one machine). "Visible" = the second animation frame after the colour message
arrived (rAF callbacks run before the frame is painted, so the second one marks the painted
frame). Targets: tap chain median <= 100 ms and <= 1.5 x viser alone (same run).

The tablet page's render settings (static/scene_render.js: no multisampling) hold on both
sides, since both are drawn by the same page; ``--msaa`` serves it without them.

Run: .venv/bin/python benchmarks/bench_web.py [--points 100000] [--repeat 15] [--msaa]
[--point-size-m 0.002] [--llvmpipe]
"""

from __future__ import annotations

import argparse
import queue
import statistics
import sys
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.web_timing import grid_cloud, init_script  # noqa: E402
from interfaces import get_condition  # noqa: E402
from interfaces.participant import ContactInput, Done, View, look_at_camera  # noqa: E402
from interfaces.web import BrowserParticipant, Tokens, WebServer  # noqa: E402
from interfaces.web.scene import client_camera, point_colours  # noqa: E402
from interfaces.web.server import SCENE_RENDER, SCENE_TAPS  # noqa: E402
from tests.chromium import ARGS, CHROMIUM, LLVMPIPE  # noqa: E402  (the tests' one launch definition)

BIG = 150_000  # bytes: a message this large is the colour update (100k x 3 bytes)
INIT = init_script(
    BIG,
    # the colour batch's arrival, its painted frame and its size
    "requestAnimationFrame(() => requestAnimationFrame(() => window.__big.push([t, now(), n])));",
    prelude='window.addEventListener("pointerdown", () => { window.__tap = now(); }, true);',
)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument(
        "--viser-click",
        action="store_true",
        help="serve the scene page without its own tap listener: taps go through viser's "
        "click, the path before 2026-12-15 (for a before/after in one checkout)",
    )
    ap.add_argument(
        "--msaa",
        action="store_true",
        help="serve the scene page without its render settings (static/scene_render.js): "
        "viser's multisampled canvas, as before 2026-12-15 afternoon (a before/after in one checkout)",
    )
    ap.add_argument(
        "--point-size-m",
        type=float,
        default=0.002,
        help="the cloud's point size (m; the grid's spacing is 0.3 m / sqrt(points))",
    )
    ap.add_argument(
        "--llvmpipe",
        action="store_true",
        help="Chromium's WebGL on Mesa's llvmpipe instead of SwiftShader (the same CPUs, "
        "another software renderer; see benchmarks/bench_web_render.py)",
    )
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    pts = grid_cloud(args.points)
    cond = get_condition("T-T")
    cam = look_at_camera((0.0, -0.3, 0.4), (0.0, 0.0, 0.0), fov_deg=(69.0, 54.0), width=640)
    server = WebServer(Tokens("BENCH"))
    if args.viser_click:
        server._pages["/scene/"] = server._pages["/scene/"].replace(SCENE_TAPS, b"")
    if args.msaa:
        server._pages["/scene/"] = server._pages["/scene/"].replace(SCENE_RENDER, b"")
    bp = BrowserParticipant(server, max_points=args.points, point_size_m=args.point_size_m, seed=0)
    contacts: list[np.ndarray] = []
    stamps: dict[str, list[float]] = {"click": [], "drawn": []}
    on_click, pick_screen, draw = bp._on_click, bp._pick_screen, bp._draw

    # server-side stamps: where the time of the tap chain goes (the tap reaches the server
    # through the page's own listener, or through viser's click if that listener is off)
    def timed_click(event):
        stamps["click"].append(time.time() * 1000.0)
        on_click(event)

    def timed_pick(u, v, size=None):
        stamps["click"].append(time.time() * 1000.0)
        return pick_screen(u, v, size)

    def timed_draw(view):
        draw(view)
        stamps["drawn"].append(time.time() * 1000.0)

    bp._draw = timed_draw  # type: ignore[method-assign]
    bp._pick_screen = timed_pick  # type: ignore[method-assign]
    server.tablet.scene.remove_click_callback(on_click)
    server.tablet.scene.on_click()(timed_click)
    stop = threading.Event()
    returned: queue.Queue[float] = queue.Queue()

    def runner() -> None:
        k = 0
        mask = None
        dmin = np.full(len(pts), np.inf)  # each point's distance to the nearest contact (xy)
        while not stop.is_set():
            view = View(
                "contacts",
                cond,
                np.array(contacts).reshape(-1, 3),
                object_points=pts,
                inlier_mask=mask,
                camera=cam,
            )
            act = bp.contacts(view)
            if isinstance(act, Done):
                return
            assert isinstance(act, ContactInput) and act.points is not None
            returned.put(time.time())
            contacts.append(act.points[0])
            k += 1
            # the same mask as from every contact, kept up to date with the new one (O(n) a tap,
            # whatever the number of contacts: constant work, as the docstring says)
            np.minimum(dmin, np.linalg.norm(pts[:, :2] - act.points[0, :2], axis=1), out=dmin)
            mask = dmin < 0.05 + 0.01 * (k % 3)

    thread = threading.Thread(target=runner, daemon=True)
    thread.start()
    taps: list[float] = []
    split: list[tuple[float, float]] = []
    arrivals: dict[str, list[float]] = {"tap": [], "alone": []}
    sizes: dict[str, list[float]] = {"tap": [], "alone": []}  # bytes of the colour message
    alone: list[float] = []
    busy: list[float] = []  # tap -> end of the page's long task the tap started
    with sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=CHROMIUM, args=LLVMPIPE if args.llvmpipe else ARGS
        )
        ctx = browser.new_context(viewport={"width": 900, "height": 700})
        ctx.add_init_script(INIT)
        page = ctx.new_page()
        page.goto(server.url())
        page.wait_for_function("document.body.dataset.step === 'contacts'", timeout=60_000)
        frame = None
        t0 = time.monotonic()
        while frame is None and time.monotonic() - t0 < 60:
            frame = next((f for f in page.frames if "/scene/" in f.url), None)
            time.sleep(0.1)
        assert frame is not None, "no scene frame"
        # wait for the first cloud (its colours are one big message) and its camera
        frame.wait_for_function("window.__big && window.__big.length >= 1", timeout=120_000)
        page.wait_for_timeout(2000)
        client = next(iter(server.tablet.get_clients().values()))
        rng = np.random.default_rng(0)
        box = page.locator("#scene").bounding_box()
        assert box is not None, "no scene iframe"
        handle = bp._handles["cloud"]
        # the scene canvas's WebGL context as the page made it (both sides draw with it)
        canvas = frame.evaluate(
            "(() => { const c = [...document.querySelectorAll('canvas')]"
            ".sort((a, b) => b.width * b.height - a.width * a.height)[0];"
            " const g = c.getContext('webgl2');"
            " const i = g.getExtension('WEBGL_debug_renderer_info');"
            " return [c.width, c.height, g.getContextAttributes().antialias,"
            " g.getParameter(g.SAMPLES), window.devicePixelRatio,"
            " g.getParameter(i.UNMASKED_RENDERER_WEBGL)]; })()"
        )
        # taps and pushes alone alternate, so both see the same machine load
        for i in range(args.repeat):
            c = client.camera
            camera = client_camera(
                np.asarray(c.position) + bp._centre, c.wxyz, c.fov, c.image_width, c.image_height
            )
            p = pts[rng.integers(len(pts))]
            while abs(p[0]) > 0.1 or abs(p[1]) > 0.1:
                p = pts[rng.integers(len(pts))]
            uv, _ = camera.project(p[None, :])
            n_before = frame.evaluate("window.__big.length")
            page.mouse.click(
                box["x"] + uv[0, 0] * box["width"] / c.image_width,
                box["y"] + uv[0, 1] * box["height"] / c.image_height,
            )
            frame.wait_for_function(f"window.__big.length > {n_before}", timeout=30_000)
            t_tap = frame.evaluate("window.__tap")
            arrived, visible, size = frame.evaluate("window.__big[window.__big.length - 1]")
            sizes["tap"].append(size)
            taps.append(visible - t_tap)
            arrivals["tap"].append(arrived - t_tap)
            # the long task the tap itself starts in the page (within 30 ms of pointer-down),
            # before the server's answer can be handled
            busy.append(
                frame.evaluate(
                    "Math.max(0, ...window.__long.filter(e => e[0] >= window.__tap - 5 && "
                    "e[0] <= window.__tap + 30).map(e => e[0] + e[1] - window.__tap))"
                )
            )
            split.append((stamps["click"][-1] - t_tap, stamps["drawn"][-1] - t_tap))
            page.wait_for_timeout(300)
            # viser alone: the same 100k-colour update pushed straight from the server
            mask = np.zeros(len(pts), dtype=bool)
            mask[rng.integers(len(pts), size=20_000 + 1000 * i)] = True
            colours = point_colours(len(pts), mask)
            n_before = frame.evaluate("window.__big.length")
            t_push = time.time() * 1000.0
            handle.colors = colours
            frame.wait_for_function(f"window.__big.length > {n_before}", timeout=30_000)
            arrived, visible, size = frame.evaluate("window.__big[window.__big.length - 1]")
            sizes["alone"].append(size)
            alone.append(visible - t_push)
            arrivals["alone"].append(arrived - t_push)
            page.wait_for_timeout(300)
        browser.close()
    stop.set()
    server.participant_actions.put({"type": "action", "name": "done", "seq": bp.page["seq"]})
    server.stop()
    med_tap, med_alone = statistics.median(taps), statistics.median(alone)
    path = "viser's click" if args.viser_click else "the scene page's own tap listener"
    print(f"points: {args.points}, repeats: {args.repeat}, taps through {path}")
    w, h, aa, samples, dpr, renderer = canvas
    print(
        f"scene canvas {w} x {h} px, DPR {dpr}, antialias {aa} ({samples} samples), "
        f"point size {args.point_size_m * 1000:g} mm; WebGL: {renderer}"
    )
    print(
        f"tap -> highlight visible   median {med_tap:7.1f} ms  (min {min(taps):.1f}, max {max(taps):.1f})"
    )
    print(
        f"viser push alone -> visible median {med_alone:7.1f} ms  (min {min(alone):.1f}, max {max(alone):.1f})"
    )
    print(
        "  of which: tap -> server click callback median "
        f"{statistics.median(a for a, _ in split):.1f} ms, -> recoloured and pushed "
        f"{statistics.median(b for _, b in split):.1f} ms"
    )
    print(
        "  colour batch handed to the page after: tap "
        f"{statistics.median(arrivals['tap']):.1f} ms, push alone "
        f"{statistics.median(arrivals['alone']):.1f} ms"
    )
    print(
        "  colour message (websocket frame carrying the 100k uint8 colours): tap "
        f"{statistics.median(sizes['tap']) / 1e3:.0f} kB, push alone "
        f"{statistics.median(sizes['alone']) / 1e3:.0f} kB"
    )
    print(
        "  the page's main thread after the tap: busy until "
        f"{statistics.median(busy):.1f} ms (0: the tap started no frame; else the batch waits for it)"
    )
    ratio = med_tap / med_alone
    print(
        f"ratio {ratio:.2f} (target <= 1.5); tap median {'<=' if med_tap <= 100 else '>'} 100 ms target"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
