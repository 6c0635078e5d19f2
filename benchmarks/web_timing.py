"""The page-side timing the browser benchmarks share (bench_web.py, bench_web_render.py).

viser receives its websocket in a Web Worker, which posts each decoded batch to the page; the
batch's typed arrays view the websocket message's buffer, whose size is read. `init_script`
wraps the page's ``Worker`` so that every batch of at least ``big_bytes`` (the colour update)
runs the caller's JavaScript at its arrival, and records the page's main-thread long tasks
(``window.__long``: [start, duration] in wall-clock ms; in software WebGL a frame of 100k
points is one). "Visible" in both benchmarks is the second animation frame after the batch
arrived (rAF callbacks run before the frame is painted, so the second one marks the painted
frame). Times are wall-clock: ``performance.timeOrigin + performance.now()``.
"""

from __future__ import annotations

import numpy as np

_TEMPLATE = """
(() => {
  window.__big = [];
  const now = () => performance.timeOrigin + performance.now();
  // the byte size of the largest typed array's buffer in a batch (the websocket message)
  const size = (v, depth) => {
    if (!v || typeof v !== "object" || depth > 4) return 0;
    if (ArrayBuffer.isView(v)) return v.buffer.byteLength;
    let n = 0;
    for (const k in v) n = Math.max(n, size(v[k], depth + 1));
    return n;
  };
__PRELUDE__
  const Orig = window.Worker;
  class Timed extends Orig {
    constructor(...a) {
      super(...a);
      this.addEventListener("message", (ev) => {
        const d = ev.data;
        if (!d || d.type !== "message_batch") return;
        const n = size(d.messages, 0);
        if (n < __BIG__) return;
        const t = now();
__ON_BATCH__
      });
    }
  }
  window.Worker = Timed;
  window.__long = [];
  try {
    new PerformanceObserver((l) => {
      for (const e of l.getEntries()) window.__long.push([performance.timeOrigin + e.startTime, e.duration]);
    }).observe({ type: "longtask", buffered: true });
  } catch (e) {}
})();
"""


def init_script(big_bytes: int, on_batch: str, prelude: str = "") -> str:
    """The init script (for ``BrowserContext.add_init_script``) that times large batches.

    ``on_batch``: JavaScript run when a batch of ``n >= big_bytes`` bytes arrives at the page,
    with ``t`` (its arrival, wall-clock ms), ``n`` and ``now()`` (wall-clock ms) in scope; it
    pushes what it measures to ``window.__big``. ``prelude``: JavaScript run first (hooks of
    the caller's own). ``window.__long`` collects the page's long tasks.
    """
    if big_bytes <= 0:
        raise ValueError(f"big_bytes must be a positive byte count; got {big_bytes}")
    if not on_batch.strip():
        raise ValueError("on_batch must be JavaScript that records the batch in window.__big")
    return (
        _TEMPLATE.replace("__BIG__", str(int(big_bytes)))
        .replace("__PRELUDE__", prelude)
        .replace("__ON_BATCH__", on_batch)
    )


def grid_cloud(n: int, dtype: type = np.float64) -> np.ndarray:
    """``n`` points (n, 3) of a square grid over 0.3 x 0.3 m at z = 0, row by row."""
    if n < 1:
        raise ValueError(f"n must be at least 1 point; got {n}")
    side = int(np.ceil(np.sqrt(n)))
    g = np.mgrid[-0.15 : 0.15 : side * 1j, -0.15 : 0.15 : side * 1j].reshape(2, -1).T[:n]
    return np.c_[g, np.zeros(len(g))].astype(dtype)
