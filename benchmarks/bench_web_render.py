"""What one software-WebGL frame of the tablet's point cloud costs, per render setting.

A probe for issue 9 section 9 (tap -> highlight <= 100 ms): a bare viser server (no front, no
runner) shows N points the way the tablet does (float32, flat shading) to headless Chromium
(SwiftShader: no GPU); the server pushes the cloud's 100k uint8 colours ``--repeat`` times and
the page stamps when the colour batch arrived and the second animation frame after it (the
painted frame, as in bench_web.py). Reported per variant: push -> visible (median, min), the
frame's main-thread long task, and the WebGL draw calls of that frame.

Variants change one setting against the base (circle points, viser's default lights with their
cascaded shadows, the default environment map, antialias as viser asks (true), DPR 1, 900 x 700
viewport, 0.002 m points at about 0.5 m): ``square`` points, ``noaa`` (the WebGL context made
without antialias, by the same getContext hook the tablet page uses), ``noshadow`` (default
lights without shadows), ``nolights`` (default lights off), ``noenv`` (no environment map),
``tiny`` / ``big`` points (0.0005 / 0.008 m), ``small`` viewport (450 x 350), ``dpr2``,
``pts10k`` / ``pts1k``, ``nopdb`` (no preserveDrawingBuffer), ``f16`` (float16 positions, viser's default), ``away`` (the camera turned away from the cloud: its vertices are
processed, no point is drawn), and combinations joined with ``+``.

``--trace``: a Chromium trace of the pushes gives the GPU process's time per frame (SwiftShader
drawing the frame and the software compositor's read-back), without the page's timing.
``--llvmpipe``: Chromium's WebGL on Mesa's llvmpipe instead (the same CPUs, another software
renderer; LIBGL_ALWAYS_SOFTWARE=1 is not needed on a machine without a GPU driver).

Run: .venv/bin/python benchmarks/bench_web_render.py [--repeat 7] [--variants base,square,...]
[--llvmpipe] [--trace]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.web_timing import grid_cloud, init_script  # noqa: E402
from tests.chromium import ARGS, CHROMIUM, LLVMPIPE  # noqa: E402

BIG = 2_500  # bytes: messages at least this large carry the colours (>= 1k points x 3 bytes)
#: the WebGL context made with the variant's options (``window.__glopts``), and its draw calls
#: counted (``window.__draws``)
GL_HOOKS = """
  window.__draws = 0;
  const opts = window.__glopts || {};
  const get = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function (kind, attrs) {
    if (kind === "webgl2" || kind === "webgl") attrs = Object.assign({}, attrs || {}, opts);
    return get.call(this, kind, attrs);
  };
  for (const C of [WebGL2RenderingContext]) {
    for (const f of ["drawArrays", "drawElements", "drawArraysInstanced", "drawElementsInstanced"]) {
      const o = C.prototype[f];
      C.prototype[f] = function (...a) { window.__draws++; return o.apply(this, a); };
    }
  }
"""
#: per colour batch: [arrival, painted frame, draw calls until then, draw calls of the first frame]
ON_BATCH = """
        const d0 = window.__draws;
        requestAnimationFrame(() => {
          const d1 = window.__draws;
          requestAnimationFrame(() => window.__big.push([t, now(), window.__draws - d0, d1 - d0]));
        });
"""
INIT = init_script(BIG, ON_BATCH, prelude=GL_HOOKS)


def run_variant(
    pw,
    name: str,
    repeat: int,
    shot: str | None = None,
    args: list[str] = ARGS,
    trace: str | None = None,
) -> dict[str, Any]:
    import viser

    parts = set(name.split("+")) - {"base"}
    n = 10_000 if "pts10k" in parts else 1_000 if "pts1k" in parts else 100_000
    size = 0.0005 if "tiny" in parts else 0.008 if "big" in parts else 0.002
    vw, vh = (450, 350) if "small" in parts else (900, 700)
    pts = grid_cloud(n, np.float32)
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    if "noshadow" in parts:
        srv.scene.configure_default_lights(True, cast_shadow=False)
    if "nolights" in parts:
        srv.scene.configure_default_lights(False, cast_shadow=False)
    if "noenv" in parts:
        srv.scene.configure_environment_map(None)
    grey = np.full((n, 3), 150, dtype=np.uint8)
    handle = srv.scene.add_point_cloud(
        "/cloud",
        pts,
        grey,
        point_size=size,
        precision="float16" if "f16" in parts else "float32",
        point_shape="square" if "square" in parts else "circle",
        point_shading="flat",
    )
    glopts = {}
    if "noaa" in parts:
        glopts["antialias"] = False
    if "nopdb" in parts:
        glopts["preserveDrawingBuffer"] = False
    browser = pw.chromium.launch(executable_path=CHROMIUM, args=args)
    try:
        ctx = browser.new_context(
            viewport={"width": vw, "height": vh}, device_scale_factor=2 if "dpr2" in parts else 1
        )
        ctx.add_init_script(f"window.__glopts = {glopts!r};".replace("False", "false"))
        ctx.add_init_script(INIT)
        page = ctx.new_page()
        page.goto(f"http://127.0.0.1:{srv.get_port()}/")
        page.wait_for_function("window.__big.length >= 1", timeout=120_000)
        t0 = time.monotonic()
        while not srv.get_clients() and time.monotonic() - t0 < 30:
            time.sleep(0.1)
        for client in srv.get_clients().values():
            client.camera.position = (0.0, -0.3, 0.4)
            # "away": the camera looks away from the cloud (vertex work only, no fragments)
            client.camera.look_at = (0.0, -0.6, 0.8) if "away" in parts else (0.0, 0.0, 0.0)
        page.wait_for_timeout(2000)
        attrs = page.evaluate(
            "(() => { const c = [...document.querySelectorAll('canvas')]"
            ".sort((a, b) => b.width * b.height - a.width * a.height)[0];"
            " const g = c.getContext('webgl2'); const a = g.getContextAttributes();"
            " return [c.width, c.height, a.antialias, g.getParameter(g.SAMPLES),"
            " g.getParameter(g.getExtension('WEBGL_debug_renderer_info').UNMASKED_RENDERER_WEBGL)]; })()"
        )
        if trace:
            browser.start_tracing(page=page, path=trace, categories=["toplevel", "gpu", "viz"])
        rng = np.random.default_rng(0)
        lat, arr, longs, draws = [], [], [], []
        for i in range(repeat):
            mask = rng.random(n) < 0.2 + 0.01 * i
            colours = grey.copy()
            colours[mask] = (0, 225, 255)
            k = page.evaluate("window.__big.length")
            t_push = time.time() * 1000.0
            handle.colors = colours
            page.wait_for_function(f"window.__big.length > {k}", timeout=30_000)
            arrived, visible, nd, _ = page.evaluate("window.__big[window.__big.length - 1]")
            lat.append(visible - t_push)
            arr.append(arrived - t_push)
            draws.append(nd)
            longs.append(
                page.evaluate(
                    f"Math.max(0, ...window.__long.filter(e => e[0] >= {arrived - 5} && "
                    f"e[0] <= {visible}).map(e => e[1]))"
                )
            )
            page.wait_for_timeout(400)
        if trace:
            browser.stop_tracing()
        if shot:
            page.screenshot(path=shot)
    finally:
        browser.close()
        srv.stop()
    return {
        "visible": statistics.median(lat),
        "min": min(lat),
        "arrived": statistics.median(arr),
        "long": statistics.median(longs),
        "draws": statistics.median(draws),
        "canvas": attrs,
        "gpu": gpu_frames(trace) if trace else [],
    }


def gpu_frames(path: str) -> list[float]:
    """Durations (ms) of the GPU process executing the page's WebGL commands, one per frame.

    In software compositing (no GPU) the renderer reads the canvas back at each commit
    (``GLES2::ReadPixels``, blocking its main thread), which makes the GPU process run the
    frame's whole command buffer at once: ``CommandBufferService:PutChanged`` on ``CrGpuMain``.
    Flushes under 2 ms (no draw) are left out.
    """
    data = json.loads(Path(path).read_text())
    events = data["traceEvents"] if isinstance(data, dict) else data
    gpu_main = {
        (e["pid"], e["tid"])
        for e in events
        if e.get("ph") == "M" and e.get("name") == "thread_name"
        if e["args"].get("name") == "CrGpuMain"
    }
    return [
        e["dur"] / 1000.0
        for e in events
        if e.get("ph") == "X" and e.get("name") == "CommandBufferService:PutChanged"
        if (e["pid"], e["tid"]) in gpu_main and e.get("dur", 0) > 2000
    ]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument(
        "--variants",
        default="base,square,noaa,noshadow,nolights,noenv,tiny,big,small,pts10k,pts1k",
    )
    ap.add_argument(
        "--llvmpipe", action="store_true", help="WebGL on Mesa's llvmpipe, not SwiftShader"
    )
    ap.add_argument(
        "--trace",
        action="store_true",
        help="record a Chromium trace of the pushes and report the GPU process's frames",
    )
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    print(f"repeats: {args.repeat}, renderer: {'llvmpipe' if args.llvmpipe else 'SwiftShader'}")
    print(
        "variant | push -> visible median (min) | batch at page | long task | draws"
        " | GPU frames: n, median (trace) | canvas w, h, antialias, samples, renderer"
    )
    with sync_playwright() as pw, tempfile.TemporaryDirectory() as tmp:
        for name in args.variants.split(","):
            r = run_variant(
                pw,
                name,
                args.repeat,
                args=LLVMPIPE if args.llvmpipe else ARGS,
                trace=str(Path(tmp) / "trace.json") if args.trace else None,
            )
            gpu = f"{len(r['gpu'])}, {statistics.median(r['gpu']):.0f} ms" if r["gpu"] else "-"
            print(
                f"{name:28s} | {r['visible']:6.0f} ({r['min']:4.0f}) ms | {r['arrived']:4.0f} ms"
                f" | {r['long']:4.0f} ms | {r['draws']:.0f} | {gpu} | {r['canvas']}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
