// Taps on the tablet scene, taken before viser's client sees them (issue 9 section 9).
//
// viser's camera controls start a render on every pointerdown (the orbit crosshair appears)
// and another on pointerup; in software WebGL one frame of 100k points takes 200-400 ms,
// and the highlight the tap causes could only be drawn in the frame after. So while the
// page's state says that taps are input (the contact step with tablet input), a primary-
// button press on the scene canvas is held back here: released without moving more than
// SLOP pixels it is a tap, sent over this page's own /api socket (normalised canvas
// position and the canvas's size; the server picks with the client camera's pose and field
// of view, which it knows) and viser never sees it; moved farther, or joined by a second
// finger, it is replayed to viser's canvas as it was, and the drag (orbit, pan, pinch) goes
// on as if nothing had been held. Without an open socket, viser's own click path takes it.
(() => {
  "use strict";
  const SLOP = 6; // px
  let state = {};
  let ws = null;
  let held = null; // {event, target, x, y} of the pointerdown being held
  let replaying = false;
  let swallowClick = 0; // time until which a click event belongs to a tap taken here

  function connect() {
    const proto = location.protocol === "https:" ? "wss://" : "ws://";
    ws = new WebSocket(proto + location.host + "/api");
    ws.onmessage = (ev) => {
      const msg = JSON.parse(ev.data);
      if (msg.type === "state") state = msg;
    };
    // the page says when taps can be taken here (the browser tests wait for it)
    ws.onopen = () => { document.documentElement.dataset.tapSocket = "open"; };
    ws.onclose = () => {
      delete document.documentElement.dataset.tapSocket;
      state = {};
      setTimeout(connect, 1000);
    };
  }

  const active = () => state.page === "scene" && state.step === "contacts" && state.taps === true;
  const plain = (e) => e.isPrimary && e.button === 0 && !(e.shiftKey || e.ctrlKey || e.altKey || e.metaKey);

  function replay() {
    const h = held;
    held = null;
    if (!h) return;
    replaying = true;
    try { h.target.dispatchEvent(new PointerEvent("pointerdown", h.event)); }
    finally { replaying = false; }
  }

  window.addEventListener("pointerdown", (e) => {
    if (replaying) return;
    if (held && e.pointerId === held.event.pointerId) held = null; // its release was lost
    if (held) { replay(); return; } // a second finger: viser gets both (pinch)
    if (!active() || !plain(e) || !(e.target instanceof HTMLCanvasElement)) return;
    if (!ws || ws.readyState !== 1) return; // no socket: viser's own click path takes it
    e.stopImmediatePropagation();
    held = { event: e, target: e.target, x: e.clientX, y: e.clientY };
  }, true);

  window.addEventListener("pointermove", (e) => {
    if (!held || replaying || e.pointerId !== held.event.pointerId) return;
    if (Math.hypot(e.clientX - held.x, e.clientY - held.y) <= SLOP) {
      e.stopImmediatePropagation();
      return;
    }
    replay(); // a drag: this move goes on to viser after the replayed press
  }, true);

  window.addEventListener("pointerup", (e) => {
    if (!held || replaying || e.pointerId !== held.event.pointerId) return;
    if (!ws || ws.readyState !== 1) { replay(); return; } // socket lost: viser's click takes it
    e.stopImmediatePropagation();
    const h = held;
    held = null;
    const r = h.target.getBoundingClientRect();
    ws.send(JSON.stringify({
      type: "tap", u: (h.x - r.left) / r.width, v: (h.y - r.top) / r.height,
      w: r.width, h: r.height, seq: state.seq,
    }));
    swallowClick = performance.now() + 500;
  }, true);

  window.addEventListener("pointercancel", (e) => {
    if (held && e.pointerId === held.event.pointerId) { held = null; e.stopImmediatePropagation(); }
  }, true);

  window.addEventListener("click", (e) => {
    if (performance.now() < swallowClick) { swallowClick = 0; e.stopImmediatePropagation(); }
  }, true);

  connect();
})();
