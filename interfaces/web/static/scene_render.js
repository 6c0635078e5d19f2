// Render settings of the tablet scene (issue 9 section 9), applied before viser's client starts.
//
// viser's client asks WebGL for an antialiased (multisampled, 4x) canvas, fixed in its bundle.
// Without a GPU (software WebGL, SwiftShader) the samples cost more than half of a frame of the
// 100k-point cloud (docs/perf/WEB.md, benchmarks/bench_web_render.py); points gain nothing from
// edge antialiasing worth that. So every WebGL context this page creates is made without it.
(() => {
  "use strict";
  const SETTINGS = { antialias: false };
  const getContext = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function (kind, attrs) {
    if (kind === "webgl2" || kind === "webgl") attrs = Object.assign({}, attrs, SETTINGS);
    return getContext.call(this, kind, attrs);
  };
  window.__surfstudyRender = SETTINGS; // what the tablet page applies (tests read it)
})();
