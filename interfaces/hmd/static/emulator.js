// HMD emulator: a head-mounted camera with the HoloLens 2 hologram field of view (43 x 29 deg)
// speaking the surfstudy-hmd protocol (docs/HMD.md) to the session's bridge. Plain Canvas 2D:
// no network, no libraries. Camera convention as segmentation.PinholeCamera (OpenCV: x right,
// y down, z forward), so a crop rectangle drawn here is exactly the server's screen_rect.
// Protocol version 3: the names, version and limits come from /hmd/protocol.js, generated from
// interfaces/hmd/protocol.py (the one definition the server parses with); in S3 the validation's
// recorded states (``execution``) replay the arm, and Approve / Edit again answer in the headset;
// the live arm of the robot-input conditions is drawn from its MuJoCo geoms (``robot``, v3).
"use strict";
(function () {
  const P = window.SURFSTUDY_HMD;
  if (!P) throw new Error("/hmd/protocol.js did not load: no protocol definitions");
  const V1_COMMANDS = P.step_commands.filter((c) => !P.v2_step_commands.includes(c));
  const FOV_H = 43.0, FOV_V = 29.0;
  const canvas = document.getElementById("view");
  const ctx = canvas.getContext("2d");
  const W = canvas.width;
  const FX = W / 2 / Math.tan((FOV_H * Math.PI) / 360);
  const H = Math.max(2, Math.round(2 * FX * Math.tan((FOV_V * Math.PI) / 360)));
  canvas.height = H;
  const CX = W / 2, CY = H / 2;

  const S = {
    connected: false, hello: null, stage: null, accepts: [], condition: null,
    cloud: new Float32Array(0), n: 0, inliers: null, contacts: [], model: null,
    mesh: null, path: null, robot: null, log: [], acks: 0, errors: 0, frames: 0,
    commands: V1_COMMANDS.slice(), execution: null, replayFrame: -1, sent: [], robotGeomsDrawn: 0,
  };
  const head = { eye: [0, -1, 0.8], yaw: Math.PI / 2, pitch: -0.5, placed: false };
  window.hmd = { state: S, head: head, camera: camera, send: (m) => send(m), project: project, protocol: P };

  // -- decoding ----------------------------------------------------------------------------
  function bytes(b64) {
    const s = atob(b64), out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  const f32 = (b64) => new Float32Array(bytes(b64).buffer);
  const u32 = (b64) => new Uint32Array(bytes(b64).buffer);
  function mask(b64, n) {
    const b = bytes(b64), out = new Uint8Array(n);
    for (let i = 0; i < n; i++) out[i] = (b[i >> 3] >> (i & 7)) & 1;
    return out;
  }

  function execution(m) {
    if (!m.n) return null;
    const g = m.geoms.length;
    const time = f32(m.time_s);
    const t0 = time[0], t1 = time[m.n - 1];
    return {
      n: m.n, g: g, geoms: m.geoms, time: time, pad: f32(m.pad_position),
      pos: f32(m.geom_position), wxyz: f32(m.geom_wxyz),
      // real time, a run longer than 20 s sped up to fit, looping (as the tablet's replay)
      speed: Math.max(1, (t1 - t0) / 20), wall0: performance.now(),
    };
  }
  function replayFrame(E, now) {
    const t0 = E.time[0], span = Math.max(E.time[E.n - 1] - t0, 1e-9);
    const t = t0 + ((((now - E.wall0) / 1000) * E.speed) % span);
    let lo = 0, hi = E.n - 1; // the last frame at or before t
    while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (E.time[mid] <= t) lo = mid; else hi = mid - 1; }
    return lo;
  }

  // -- head camera -------------------------------------------------------------------------
  function axes() {
    const cp = Math.cos(head.pitch);
    const f = [cp * Math.cos(head.yaw), cp * Math.sin(head.yaw), Math.sin(head.pitch)];
    let r = [f[1], -f[0], 0]; // f x up(z)
    const rl = Math.hypot(r[0], r[1]) || 1;
    r = [r[0] / rl, r[1] / rl, 0];
    const d = [f[1] * r[2] - f[2] * r[1], f[2] * r[0] - f[0] * r[2], f[0] * r[1] - f[1] * r[0]];
    return { r: r, d: d, f: f };
  }
  function camera() {
    const a = axes(), e = head.eye;
    return {
      K: [[FX, 0, CX], [0, FX, CY], [0, 0, 1]],
      T_world_camera: [
        [a.r[0], a.d[0], a.f[0], e[0]],
        [a.r[1], a.d[1], a.f[1], e[1]],
        [a.r[2], a.d[2], a.f[2], e[2]],
        [0, 0, 0, 1],
      ],
      width: W, height: H,
    };
  }
  function project(p, a) {
    a = a || axes();
    const q0 = p[0] - head.eye[0], q1 = p[1] - head.eye[1], q2 = p[2] - head.eye[2];
    const z = q0 * a.f[0] + q1 * a.f[1] + q2 * a.f[2];
    if (z <= 1e-6) return null;
    const x = q0 * a.r[0] + q1 * a.r[1] + q2 * a.r[2];
    const y = q0 * a.d[0] + q1 * a.d[1] + q2 * a.d[2];
    return [(FX * x) / z + CX, (FX * y) / z + CY, z];
  }
  function lookAt(eye, target) {
    const v = [target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]];
    head.eye = eye.slice();
    head.yaw = Math.atan2(v[1], v[0]);
    head.pitch = Math.atan2(v[2], Math.hypot(v[0], v[1]));
    head.placed = true;
  }
  function placeHead() {
    if (head.placed) return;
    if (S.hello && S.hello.viewpoint) { lookAt(S.hello.viewpoint.eye, S.hello.viewpoint.target); return; }
    if (!S.n) return;
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < S.n; i++) for (let k = 0; k < 3; k++) {
      const v = S.cloud[3 * i + k]; if (v < lo[k]) lo[k] = v; if (v > hi[k]) hi[k] = v;
    }
    const c = [0, 1, 2].map((k) => (lo[k] + hi[k]) / 2);
    const size = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 0.1);
    lookAt([c[0], c[1] - 1.6 * size, c[2] + 1.2 * size], c);
  }

  // -- drawing -----------------------------------------------------------------------------
  function draw() {
    S.frames++;
    ctx.fillStyle = "#000";
    ctx.fillRect(0, 0, W, H);
    const a = axes();
    if (S.mesh) {
      ctx.fillStyle = "rgba(255, 220, 0, 0.35)";
      const v = S.mesh.v, t = S.mesh.t;
      for (let i = 0; i < t.length; i += 3) {
        const p0 = project([v[3 * t[i]], v[3 * t[i] + 1], v[3 * t[i] + 2]], a);
        const p1 = project([v[3 * t[i + 1]], v[3 * t[i + 1] + 1], v[3 * t[i + 1] + 2]], a);
        const p2 = project([v[3 * t[i + 2]], v[3 * t[i + 2] + 1], v[3 * t[i + 2] + 2]], a);
        if (!p0 || !p1 || !p2) continue;
        ctx.beginPath(); ctx.moveTo(p0[0], p0[1]); ctx.lineTo(p1[0], p1[1]); ctx.lineTo(p2[0], p2[1]);
        ctx.fill();
      }
    }
    for (let pass = 0; pass < 2; pass++) {
      ctx.fillStyle = pass ? "#2ee66b" : "#8a8a8a";
      for (let i = 0; i < S.n; i++) {
        const inl = S.inliers ? S.inliers[i] : 0;
        if (inl !== pass) continue;
        const p = project([S.cloud[3 * i], S.cloud[3 * i + 1], S.cloud[3 * i + 2]], a);
        if (p) ctx.fillRect(Math.round(p[0]) - 1, Math.round(p[1]) - 1, 3, 3);
      }
    }
    if (S.path) {
      const pos = S.path.pos;
      for (let i = 0; i + 1 < S.path.n; i++) {
        const p = project([pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]], a);
        const q = project([pos[3 * i + 3], pos[3 * i + 4], pos[3 * i + 5]], a);
        if (!p || !q) continue;
        ctx.strokeStyle = S.path.contact[i] && S.path.contact[i + 1] ? "#33d6ff" : "#335f6b";
        ctx.beginPath(); ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); ctx.stroke();
      }
    }
    if (S.execution) drawReplay(S.execution, a);
    if (S.robot && S.robot.geoms) { // v3: the arm's MuJoCo geoms, as the tablet draws it
      drawGeoms(S.robot.geoms, S.robot.pos, S.robot.wxyz, 0, a);
      S.robotGeomsDrawn++;
    } else if (S.robot) { // a version-2 server, or a driver without a MuJoCo model: a polyline
      ctx.strokeStyle = "#ff9d2e"; ctx.lineWidth = 4; ctx.beginPath();
      let started = false;
      for (const l of S.robot.links) {
        const p = project(l, a);
        if (!p) { started = false; continue; }
        if (started) ctx.lineTo(p[0], p[1]); else ctx.moveTo(p[0], p[1]);
        started = true;
      }
      ctx.stroke(); ctx.lineWidth = 1;
      const t = project(S.robot.tcp, a);
      if (t) { ctx.fillStyle = "#ffd9a8"; ctx.beginPath(); ctx.arc(t[0], t[1], 5, 0, 2 * Math.PI); ctx.fill(); }
    }
    ctx.fillStyle = "#ff3b3b";
    for (const c of S.contacts) {
      const p = project(c, a);
      if (p) { ctx.beginPath(); ctx.arc(p[0], p[1], 4, 0, 2 * Math.PI); ctx.fill(); }
    }
    if (drag && drag.rect) {
      ctx.strokeStyle = "#fff"; ctx.setLineDash([5, 4]);
      ctx.strokeRect(drag.x0, drag.y0, drag.x - drag.x0, drag.y - drag.y0);
      ctx.setLineDash([]);
    }
    ctx.strokeStyle = "rgba(255,255,255,0.6)"; // gaze cursor
    ctx.beginPath(); ctx.arc(CX, CY, 6, 0, 2 * Math.PI); ctx.stroke();
  }
  // The validation's replay: every robot geom at the recorded frame, far ones first (painter's
  // order); capsules as round-capped strokes, cylinders and boxes as the hull of their
  // projected rims / corners, spheres as discs; the pad's executed trace in orange.
  function zAxis(q) {
    const w = q[0], x = q[1], y = q[2], z = q[3];
    return [2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)];
  }
  function rotate(q, v) {
    const w = q[0], x = q[1], y = q[2], z = q[3];
    const R = [
      [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ];
    return [0, 1, 2].map((i) => R[i][0] * v[0] + R[i][1] * v[1] + R[i][2] * v[2]);
  }
  function hull(pts) { // 2D convex hull (monotone chain)
    pts = pts.slice().sort((p, q) => p[0] - q[0] || p[1] - q[1]);
    const cross = (o, p, q) => (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0]);
    const lower = [], upper = [];
    for (const p of pts) { while (lower.length >= 2 && cross(lower[lower.length - 2], lower[lower.length - 1], p) <= 0) lower.pop(); lower.push(p); }
    for (let i = pts.length - 1; i >= 0; i--) { const p = pts[i]; while (upper.length >= 2 && cross(upper[upper.length - 2], upper[upper.length - 1], p) <= 0) upper.pop(); upper.push(p); }
    return lower.slice(0, -1).concat(upper.slice(0, -1));
  }
  function fillHull(points3, a) {
    const px = [];
    for (const p of points3) { const q = project(p, a); if (!q) return; px.push(q); }
    const h = hull(px);
    ctx.beginPath(); ctx.moveTo(h[0][0], h[0][1]);
    for (let i = 1; i < h.length; i++) ctx.lineTo(h[i][0], h[i][1]);
    ctx.closePath(); ctx.fill(); ctx.stroke();
  }
  function drawReplay(E, a) {
    const k = replayFrame(E, performance.now());
    S.replayFrame = k;
    ctx.strokeStyle = "#ff7800"; ctx.lineWidth = 2; ctx.beginPath(); // the pad's trace
    let started = false;
    for (let i = 0; i <= k; i++) {
      const p = project([E.pad[3 * i], E.pad[3 * i + 1], E.pad[3 * i + 2]], a);
      if (!p) { started = false; continue; }
      if (started) ctx.lineTo(p[0], p[1]); else ctx.moveTo(p[0], p[1]);
      started = true;
    }
    ctx.stroke();
    drawGeoms(E.geoms, E.pos, E.wxyz, k, a);
  }
  // Robot geoms at frame k of (frames, g, 3) positions and (frames, g, 4) wxyz: the replay's
  // recorded frame, or the live arm's one frame (version 3 ``robot`` message).
  function drawGeoms(geoms, pos, wxyz, k, a) {
    const g = geoms.length, order = [];
    for (let j = 0; j < g; j++) {
      const o = 3 * (k * g + j), c = [pos[o], pos[o + 1], pos[o + 2]];
      const p = project(c, a);
      if (p) order.push([p[2], j, c]);
    }
    order.sort((u, v) => v[0] - u[0]);
    for (const [depth, j, c] of order) {
      const gm = geoms[j], o = 4 * (k * g + j);
      const q = [wxyz[o], wxyz[o + 1], wxyz[o + 2], wxyz[o + 3]];
      const rgb = gm.rgba.slice(0, 3).map((v) => Math.round(255 * v));
      ctx.fillStyle = ctx.strokeStyle = "rgb(" + rgb.join(",") + ")";
      const r = gm.size[0], h = gm.size[1];
      if (gm.shape === "capsule") {
        const z = zAxis(q);
        const p0 = project(c.map((v, i) => v + h * z[i]), a), p1 = project(c.map((v, i) => v - h * z[i]), a);
        if (!p0 || !p1) continue;
        ctx.lineCap = "round"; ctx.lineWidth = Math.max(1, (2 * r * FX) / depth);
        ctx.beginPath(); ctx.moveTo(p0[0], p0[1]); ctx.lineTo(p1[0], p1[1]); ctx.stroke();
        ctx.lineCap = "butt";
      } else if (gm.shape === "sphere") {
        const p = project(c, a);
        ctx.beginPath(); ctx.arc(p[0], p[1], Math.max(1, (r * FX) / depth), 0, 2 * Math.PI); ctx.fill();
      } else {
        const pts = [];
        if (gm.shape === "box") {
          for (const sx of [-1, 1]) for (const sy of [-1, 1]) for (const sz of [-1, 1]) {
            const d = rotate(q, [sx * gm.size[0], sy * gm.size[1], sz * gm.size[2]]);
            pts.push(c.map((v, i) => v + d[i]));
          }
        } else { // cylinder: its two rims
          for (let i = 0; i < 16; i++) {
            const t = (2 * Math.PI * i) / 16;
            for (const sz of [-h, h]) {
              const d = rotate(q, [r * Math.cos(t), r * Math.sin(t), sz]);
              pts.push(c.map((v, m) => v + d[m]));
            }
          }
        }
        ctx.lineWidth = 1;
        fillHull(pts, a);
      }
    }
    ctx.lineWidth = 1;
  }
  let pending = false;
  function redraw() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => { pending = false; draw(); });
  }

  // -- protocol ----------------------------------------------------------------------------
  const token = new URLSearchParams(location.search).get("token") || "";
  const ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
  let nextId = 1;
  function send(msg) {
    // the client types and step commands of the one definition (protocol.py)
    if (!P.client_types.includes(msg.type)) throw new Error("not a client message type: " + msg.type);
    if (msg.type === "step" && !S.commands.includes(msg.command)) {
      note("not available now: " + msg.command + " (now: " + S.commands.join(", ") + ")", "err");
      return null;
    }
    msg.id = nextId++;
    S.sent.push(msg.type + (msg.command ? ":" + msg.command : ""));
    ws.send(JSON.stringify(msg));
    return msg.id;
  }
  function note(text, cls) {
    S.log.push(text);
    const el = document.createElement("div");
    el.textContent = text;
    if (cls) el.className = cls;
    const log = document.getElementById("log");
    log.appendChild(el);
    log.scrollTop = log.scrollHeight;
  }
  const $ = (id) => document.getElementById(id);
  function status() {
    $("conn").textContent = S.connected ? "connected" : "closed";
    $("stage").textContent = S.stage || "-";
    $("cond").textContent = S.condition ? "(" + S.condition + ")" : "";
    $("accepts").textContent = S.accepts.join(", ") || "-";
    $("ncloud").textContent = S.n;
    $("ninl").textContent = S.inliers ? S.inliers.reduce((x, y) => x + y, 0) : "-";
    $("ncontacts").textContent = S.contacts.length;
    $("nmesh").textContent = S.mesh ? S.mesh.t.length / 3 + " triangles" : "-";
    $("npath").textContent = S.path ? S.path.n + " poses" : "-";
    $("model").textContent = S.model || "-";
    $("version").textContent = S.hello ? "v" + S.hello.version : "-";
    $("replay").textContent = S.execution ? S.execution.n + " frames" : "-";
    for (const cmd of P.step_commands) {
      const b = $(cmd);
      if (b) b.disabled = !S.connected || !S.commands.includes(cmd);
    }
  }
  ws.onopen = () => ws.send(JSON.stringify({ type: "hello", protocol: P.protocol, version: P.version, token: token, client: "emulator" }));
  ws.onclose = (ev) => { S.connected = false; note("closed (" + ev.code + ")", "err"); status(); };
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    switch (m.type) {
      case "hello": S.hello = m; S.connected = true; note("hello: " + m.protocol + " v" + m.version); break;
      case "stage":
        S.stage = m.stage; S.accepts = m.accepts; S.condition = m.condition;
        S.commands = m.commands || V1_COMMANDS.slice(); // v2 names the step commands allowed now
        break;
      case "execution": S.execution = execution(m); S.replayFrame = -1; break;
      case "cloud": S.n = m.n; S.cloud = m.n ? f32(m.points) : new Float32Array(0); S.inliers = null; placeHead(); break;
      case "inliers": S.inliers = m.mask === null ? null : mask(m.mask, m.n); break;
      case "contacts": S.contacts = m.points; break;
      case "model": S.model = m.primitive; break;
      case "mesh": S.mesh = m.nv ? { v: f32(m.vertices), t: u32(m.triangles) } : null; break;
      case "robot":
        S.robot = m;
        if (m.geoms) { m.pos = f32(m.geom_position); m.wxyz = f32(m.geom_wxyz); }
        break;
      case "path": S.path = m.n ? { n: m.n, pos: f32(m.positions), contact: mask(m.in_contact, m.n) } : null; break;
      case "ack": S.acks++; note("ok: " + m.of + (m.point ? " at " + m.point.map((v) => v.toFixed(3)).join(", ") : ""), "ack"); break;
      case "error": S.errors++; note(m.code + ": " + m.message, "err"); break;
    }
    if (m.type !== "robot") status();
    redraw();
  };

  // -- input -------------------------------------------------------------------------------
  let drag = null;
  function pixel(ev) {
    const b = canvas.getBoundingClientRect();
    return [(ev.clientX - b.left) * (W / b.width), (ev.clientY - b.top) * (H / b.height)];
  }
  canvas.addEventListener("mousedown", (ev) => {
    const [x, y] = pixel(ev);
    drag = { x0: x, y0: y, x: x, y: y, rect: ev.shiftKey, guide: ev.ctrlKey, moved: 0, yaw: head.yaw, pitch: head.pitch, sent: 0 };
    if (drag.guide) guideAt(x, y);
  });
  // Ctrl+drag: the hand-guiding handle (robot conditions): the pad follows the surface point
  // under the cursor, pressing with the slider's force; letting go lifts it off.
  function rayAt(x, y) {
    const a = axes();
    const du = (x - CX) / FX, dv = (y - CY) / FX;
    return [0, 1, 2].map((k) => a.f[k] + du * a.r[k] + dv * a.d[k]);
  }
  function guideAt(x, y) {
    const now = performance.now();
    if (drag && now - drag.sent < 50) return; // at most 20 guide requests a second
    if (drag) drag.sent = now;
    const press = Number(document.getElementById("press").value);
    send({ type: "guide", origin: head.eye.slice(), direction: rayAt(x, y), press_force_n: press });
  }
  window.addEventListener("mousemove", (ev) => {
    if (!drag) return;
    const [x, y] = pixel(ev);
    drag.moved = Math.max(drag.moved, Math.hypot(x - drag.x0, y - drag.y0));
    drag.x = x; drag.y = y;
    if (drag.guide) { guideAt(x, y); return; }
    if (!drag.rect) {
      head.yaw = drag.yaw + (x - drag.x0) * 0.004;
      head.pitch = Math.max(-1.5, Math.min(1.5, drag.pitch - (y - drag.y0) * 0.004));
    }
    redraw();
  });
  window.addEventListener("mouseup", () => {
    if (!drag) return;
    const d = drag;
    drag = null;
    if (d.guide) {
      send({ type: "guide", release: true });
    } else if (d.rect && d.moved > 3) {
      const clamp = (v, hi) => Math.max(0, Math.min(hi, v));
      const u0 = clamp(Math.min(d.x0, d.x), W), u1 = clamp(Math.max(d.x0, d.x), W);
      const v0 = clamp(Math.min(d.y0, d.y), H), v1 = clamp(Math.max(d.y0, d.y), H);
      send({ type: "crop_rect", rect: [u0, v0, u1, v1], camera: camera(), keep_inside: false });
    } else if (d.moved <= 3) {
      send({ type: "pick_ray", origin: head.eye.slice(), direction: rayAt(d.x0, d.y0) });
    }
    redraw();
  });
  for (const cmd of P.step_commands) {
    const b = $(cmd);
    if (b) b.addEventListener("click", () => send({ type: "step", command: cmd }));
  }
  // the replay runs in real time: redraw while there is one
  setInterval(() => { if (S.execution) redraw(); }, 50);
  window.addEventListener("keydown", (ev) => {
    const a = axes(), s = 0.03, k = ev.key.toLowerCase();
    const move = { w: a.f, s: a.f.map((v) => -v), d: a.r, a: a.r.map((v) => -v), e: [0, 0, 1], q: [0, 0, -1] }[k];
    if (move) { head.eye = head.eye.map((v, i) => v + s * move[i]); redraw(); return; }
    const cmd = { n: "next", u: "undo", c: "clear" }[k];
    if (cmd) send({ type: "step", command: cmd });
  });
  status();
  draw();
})();
