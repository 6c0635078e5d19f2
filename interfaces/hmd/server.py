"""The HMD bridge: a JSON-over-WebSocket server a head-mounted client connects to (docs/HMD.md).

The session owns the task and decides what the participant may see: it calls
:meth:`HmdServer.show` with a view (any object with the fields of `interfaces.View`: stage,
condition, contact_points, object_points, inlier_mask, model, model_params, surface, path) and
the server sends the HMD what the view carries (a field that is None is cleared on the client),
sending only what changed. Client input becomes actions (`interfaces.hmd.actions`: picks,
crops, steps, hand-guiding) handed to the session's ``on_action`` callback and put on
:attr:`HmdServer.actions`; what the view's condition and stage do not allow is refused with
an ``error`` message, and the connection stays open.

Security: bound to 127.0.0.1 unless told otherwise; a client must present the session's token
(``?token=`` in the URL or in its first message, ``hello``), else it gets nothing and is closed.
The same port serves the HMD emulator page (``/hmd?token=...``).

Version 2 (a client saying version 1 is served version 1: no ``execution`` messages, no
``approve`` / ``reject``): in S3 the server sends the validation's recorded states as one
``execution`` message (joints, pad pose, and the robot geoms' world poses per frame, by MuJoCo
forward kinematics of the recorded joints), and takes ``step`` ``approve`` / ``reject`` only in
S3 of a condition whose display is the HMD. Version 3 (only to version-3 connections): the
``robot`` message of a MuJoCo driver also carries every robot geom's world pose now, so the
device draws the live arm as the tablet does.
"""

from __future__ import annotations

import hmac
import json
import math
import queue
import threading
import urllib.parse
from collections.abc import Callable
from http import HTTPStatus
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response
from websockets.sync.server import Server, ServerConnection, serve

import segmentation
from interfaces.hmd.actions import (
    CROP_TYPES,
    Action,
    CropAction,
    GuideAction,
    PickAction,
    StepAction,
)
from interfaces.hmd.picking import pick_on_ray
from interfaces.hmd.protocol import (
    PROTOCOL,
    SUPPORTED_VERSIONS,
    V2_STEP_COMMANDS,
    VERSION,
    ClientMessage,
    HmdProtocolError,
    encode_f32,
    parse_client_message,
    protocol_js,
)
from interfaces.hmd.scene import Scene, dump, geom_fields
from interfaces.task import CropEdit

__all__ = [
    "HMD_FOV_DEG",
    "MAX_EXECUTION_FRAMES",
    "HmdServer",
    "execution_message",
    "live_geom_poses",
]

#: HoloLens 2 hologram field of view, horizontal x vertical (degrees)
HMD_FOV_DEG = (43.0, 29.0)
CLOSE_UNAUTHORIZED = 4001
CLOSE_VERSION = 4002
#: the most frames of an ``execution`` message (a longer record is thinned evenly, ends kept)
MAX_EXECUTION_FRAMES = 600


class HmdServer:
    """The WebSocket bridge of one session (see the module docstring and docs/HMD.md).

    ``token``: the session's access token (made by the session; compared in constant time).
    ``port`` 0 picks a free port (:attr:`port` after :meth:`start`). ``max_points``: the cloud
    is downsampled to at most this many points (seeded by ``seed``) for the device.
    ``pick_radius_deg``: default angular radius of a ``pick_ray``. ``viewpoint``: optional
    (eye, target, up) the emulator's head starts at. ``on_action(action)`` is called from the
    connection's thread; a ValueError it raises is sent back as a ``rejected`` error; what it
    returns (a JSON-able dict or None) goes into the ``ack``.
    """

    def __init__(
        self,
        token: str,
        *,
        host: str = "127.0.0.1",
        port: int = 0,
        max_points: int = 20000,
        seed: int = 0,
        pick_radius_deg: float = 2.0,
        depth_tolerance_m: float = 0.03,
        viewpoint: tuple[ArrayLike, ArrayLike, ArrayLike] | None = None,
        session: str = "",
        on_action: Callable[[Action], dict[str, Any] | None] | None = None,
        auth_timeout_s: float = 10.0,
    ) -> None:
        if not isinstance(token, str) or len(token) < 8:
            raise ValueError("token must be a string of at least 8 characters (the session's)")
        if not isinstance(max_points, int) or max_points < 1:
            raise ValueError(f"max_points must be a positive integer; got {max_points!r}")
        if not 0 < pick_radius_deg <= 10:
            raise ValueError(f"pick_radius_deg must be in (0, 10]; got {pick_radius_deg}")
        self._token = token
        self.host = host
        self._port = int(port)
        self.max_points = max_points
        self.seed = int(seed)
        self.pick_radius_deg = float(pick_radius_deg)
        self.depth_tolerance_m = float(depth_tolerance_m)
        self.viewpoint = (
            None
            if viewpoint is None
            else {
                k: np.asarray(v, dtype=float).tolist()
                for k, v in zip(("eye", "target", "up"), viewpoint, strict=True)
            }
        )
        self.session = session
        self.on_action = on_action
        self.auth_timeout_s = float(auth_timeout_s)
        self.actions: queue.Queue[Action] = queue.Queue()
        self._lock = threading.RLock()  # the scene, the state and the client list
        self._broadcast = threading.RLock()  # one show() at a time, in order
        self._clients: dict[ServerConnection, threading.Lock] = {}
        self._versions: dict[ServerConnection, int] = {}  # the version each connection speaks
        self._exec_source: Any = None  # the record the cached execution message is of
        self._robot_before_v3 = ""  # the last robot message without the geoms (versions 1, 2)
        self._exec_text = ""
        self._url_authed: set[int] = set()
        self._state: dict[str, str] = {}  # last message text per type (stage, cloud, ...)
        self._scene = Scene(max_points=max_points, seed=int(seed))
        self._server: Server | None = None
        self._thread: threading.Thread | None = None

    # -- life cycle -------------------------------------------------------------------------
    def start(self) -> HmdServer:
        if self._server is not None:
            raise RuntimeError("the HMD server is already running")
        self._server = serve(
            self._handle,
            self.host,
            self._port,
            process_request=self._process_request,
            compression=None,
            max_size=2**20,
        )
        self._port = int(self._server.socket.getsockname()[1])
        self._thread = threading.Thread(
            target=self._server.serve_forever, name="HmdServer", daemon=True
        )
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop serving and close every device's connection (code 1001, going away)."""
        if self._server is not None:
            with self._lock:
                clients = list(self._clients)
            for conn in clients:
                conn.close(1001, "the session ended")
            self._server.shutdown()
            if self._thread is not None:
                self._thread.join(timeout=5)
            self._server = None
            self._thread = None

    def __enter__(self) -> HmdServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    @property
    def port(self) -> int:
        return self._port

    @property
    def url(self) -> str:
        """WebSocket URL without the token (send it in ``hello``)."""
        return f"ws://{self.host}:{self._port}/ws"

    def page_url(self) -> str:
        """The HMD emulator page's URL with the token (hand it only to the lab's own browser)."""
        return f"http://{self.host}:{self._port}/hmd?token={urllib.parse.quote(self._token)}"

    @property
    def n_clients(self) -> int:
        with self._lock:
            return len(self._clients)

    @property
    def cloud_points(self) -> NDArray[np.float64]:
        """The downsampled cloud the device has (what a ``pick_ray`` picks from)."""
        with self._lock:
            return self._scene.cloud.copy()

    @property
    def cloud_indices(self) -> NDArray[np.int64]:
        """Indices of :attr:`cloud_points` in the view's object_points."""
        with self._lock:
            return self._scene.cloud_idx.copy()

    # -- session -> device ------------------------------------------------------------------
    def reset(self) -> None:
        """Forget what was shown: a new session starts, and a device connecting now must not be
        replayed the previous session's stage (its S3 would look open before this one's is)."""
        with self._broadcast, self._lock:
            self._state.clear()

    def show(self, view: Any) -> None:
        """Send the device what ``view`` carries (see the module docstring); only changes go out.

        Calls from several threads (the session, a device's action handler) are serialised,
        so every device gets the views in the order they were shown."""
        with self._broadcast:
            with self._lock:
                msgs = [*self._scene.messages(view), ("execution", self._execution(view))]
                changed = [t for t in msgs if self._state.get(t[0]) != t[1]]
                for kind, text in changed:
                    self._state[kind] = text
                clients = [
                    (c, lk, self._versions.get(c, VERSION)) for c, lk in self._clients.items()
                ]
            for conn, lock, version in clients:
                for kind, text in changed:
                    if version >= 2 or kind != "execution":
                        self._send(conn, lock, text)

    def _execution(self, view: Any) -> str:
        """The ``execution`` message of the view's validation record (cached per record)."""
        record = getattr(getattr(view, "validation", None), "execution", None)
        if record is None or not len(record.time_s):
            self._exec_source = None
            return dump({"type": "execution", "n": 0})
        if record is not self._exec_source:
            self._exec_text = dump(execution_message(record))
            self._exec_source = record
        return self._exec_text

    def show_robot(self, state: Any, *, cell: Any = None, **extra: Any) -> None:
        """Send the arm's state (a `robot.RobotState`; ``extra``: e.g. the real-time factor)
        as a ``robot`` message, for the device to draw the arm. With the driver's MuJoCo
        ``cell`` (a `robot.WorkCell`) a version-3 connection also gets every robot geom's
        world pose now (`live_geom_poses`), the arm as the tablet draws it; older ones get
        the joints and the polyline only."""
        poses = None if cell is None else live_geom_poses(cell, state)
        text = Scene.robot_message(state, poses, **extra)
        old = text if poses is None else Scene.robot_message(state, **extra)
        with self._broadcast:
            with self._lock:
                self._state["robot"] = text
                self._robot_before_v3 = old
                clients = [
                    (c, lk, self._versions.get(c, VERSION)) for c, lk in self._clients.items()
                ]
            for conn, lock, version in clients:
                self._send(conn, lock, text if version >= 3 else old)

    # -- connections ------------------------------------------------------------------------
    def _token_ok(self, given: str | None) -> bool:
        return isinstance(given, str) and hmac.compare_digest(
            given.encode("utf-8"), self._token.encode("utf-8")
        )

    def _process_request(self, conn: ServerConnection, request: Request) -> Response | None:
        parts = urllib.parse.urlsplit(request.path)
        query = urllib.parse.parse_qs(parts.query)
        given = query.get("token", [None])[0]
        if parts.path in ("/hmd", "/hmd/"):
            if not self._token_ok(given):
                return _http(HTTPStatus.FORBIDDEN, "text/plain", b"wrong or missing token\n")
            page = resources.files("interfaces.hmd").joinpath("static/emulator.html").read_bytes()
            return _http(HTTPStatus.OK, "text/html; charset=utf-8", page)
        if parts.path == "/hmd/protocol.js":  # the page's copy of the one definition
            return _http(
                HTTPStatus.OK, "text/javascript; charset=utf-8", protocol_js().encode("utf-8")
            )
        if parts.path in ("/hmd/emulator.js",):
            js = resources.files("interfaces.hmd").joinpath("static/emulator.js").read_bytes()
            return _http(HTTPStatus.OK, "text/javascript; charset=utf-8", js)
        if parts.path != "/ws":
            return _http(HTTPStatus.NOT_FOUND, "text/plain", b"not found\n")
        if given is not None:
            if not self._token_ok(given):
                return _http(HTTPStatus.FORBIDDEN, "text/plain", b"wrong token\n")
            with self._lock:
                self._url_authed.add(id(conn))
        return None

    def _handle(self, conn: ServerConnection) -> None:
        lock = threading.Lock()
        with self._lock:
            url_ok = id(conn) in self._url_authed
            self._url_authed.discard(id(conn))
        try:
            hello = self._hello(conn, lock, url_ok)
            if hello is None:
                return
            # Registered and greeted under the connection's send lock: a concurrent show()
            # waits, so the device gets hello, then the scene, then newer changes.
            version = int(json.loads(hello)["version"])
            with lock:
                with self._lock:
                    self._clients[conn] = lock
                    self._versions[conn] = version
                    snapshot = [
                        self._robot_before_v3 if kind == "robot" and version < 3 else text
                        for kind, text in self._state.items()
                        if version >= 2 or kind != "execution"
                    ]
                conn.send(hello)
                for text in snapshot:
                    conn.send(text)
            for frame in conn:
                reply = self._reply(frame, version)
                self._send(conn, lock, dump(reply))
        except ConnectionClosed:
            pass
        finally:
            with self._lock:
                self._clients.pop(conn, None)
                self._versions.pop(conn, None)

    def _hello(self, conn: ServerConnection, lock: threading.Lock, url_ok: bool) -> str | None:
        """Check the first message: the server's hello to send, or None after an error and close."""
        try:
            first = conn.recv(timeout=self.auth_timeout_s)
        except TimeoutError:
            return self._refuse(conn, lock, "no hello within the time allowed")
        try:
            msg = parse_client_message(first)
        except HmdProtocolError as err:
            return self._refuse(conn, lock, f"the first message must be hello: {err}")
        if msg.type != "hello":
            return self._refuse(conn, lock, f"the first message must be hello; got {msg.type}")
        if not (url_ok or self._token_ok(msg.fields["token"])):
            return self._refuse(conn, lock, "wrong or missing session token")
        if msg.fields["version"] not in SUPPORTED_VERSIONS:
            *rest, last = (str(v) for v in SUPPORTED_VERSIONS)
            spoken = f"{', '.join(rest)} and {last}" if rest else last
            self._send(
                conn,
                lock,
                _error(
                    "unsupported_version",
                    f"this server speaks {PROTOCOL} versions {spoken}; got {msg.fields['version']}",
                    msg,
                ),
            )
            conn.close(CLOSE_VERSION, "unsupported version")
            return None
        hello = {
            "type": "hello",
            "protocol": PROTOCOL,
            "version": msg.fields["version"],  # the version this connection speaks
            "session": self.session,
            "fov_deg": list(HMD_FOV_DEG),
            "pick_radius_deg": self.pick_radius_deg,
            "viewpoint": self.viewpoint,
        }
        return dump(hello)

    def _refuse(self, conn: ServerConnection, lock: threading.Lock, text: str) -> str | None:
        """Send an ``unauthorized`` error and close (4001); None: there is no hello to send."""
        self._send(conn, lock, _error("unauthorized", text, None))
        conn.close(CLOSE_UNAUTHORIZED, "unauthorized")
        return None

    @staticmethod
    def _send(conn: ServerConnection, lock: threading.Lock, text: str) -> None:
        try:
            with lock:
                conn.send(text)
        except ConnectionClosed:
            pass

    # -- device -> session ------------------------------------------------------------------
    def _reply(self, frame: str | bytes, version: int = VERSION) -> dict[str, Any]:
        msg: ClientMessage | None = None
        try:
            msg = parse_client_message(frame)
            if msg.type == "hello":
                raise HmdProtocolError("bad_message", "hello is only accepted as the first message")
            with self._lock:
                accepts, stage = self._scene.accepts, self._scene.stage
                commands = self._scene.commands
            if msg.type not in accepts:
                raise HmdProtocolError(
                    "not_accepted",
                    f"{msg.type} is not accepted in stage {stage!r} of this condition; "
                    f"accepted now: {', '.join(accepts)}",
                )
            if msg.type == "step" and msg.fields["command"] in V2_STEP_COMMANDS:
                cmd = msg.fields["command"]
                if version < 2:
                    raise HmdProtocolError(
                        "bad_message",
                        f"step.command {cmd!r} needs protocol version 2; this connection "
                        f"speaks version {version}: next, undo, clear",
                    )
                if cmd not in commands:
                    raise HmdProtocolError(
                        "not_accepted",
                        f"step {cmd} is accepted only in stage 'plan_validate' of a condition "
                        f"whose display is the HMD; now: stage {stage!r}, commands "
                        f"{', '.join(commands)}",
                    )
            action, extra = self._action(msg)
            self.actions.put(action)
            result = None
            if self.on_action is not None:
                try:
                    result = self.on_action(action)
                except ValueError as err:
                    raise HmdProtocolError("rejected", str(err)) from None
            return {"type": "ack", "id": msg.id, "of": msg.type, **extra, "result": result}
        except HmdProtocolError as err:
            if msg is None:
                return json.loads(_error(err.code, str(err), None, rid=err.id, of=err.of))
            return json.loads(_error(err.code, str(err), msg))

    def _action(self, msg: ClientMessage) -> tuple[Action, dict[str, Any]]:
        f = msg.fields
        if msg.type == "guide":
            if f["ray"] is None:
                return GuideAction(f["target"], f["press_force_n"], f["release"]), {}
            p, oi, info = self._pick(f["ray"])
            return GuideAction(p.copy(), f["press_force_n"], False, oi), info
        if msg.type == "pick_ray":
            p, oi, info = self._pick(f)
            return PickAction(p[None].copy(), np.array([oi])), info
        if msg.type == "pick_points":
            pts = f["points"]
            return PickAction(pts, np.full(len(pts), -1, dtype=np.int64)), {"n": len(pts)}
        if msg.type in CROP_TYPES:
            return CropAction(self._crop_edit(msg)), {}
        return StepAction(f["command"]), {"command": f["command"]}

    def _pick(self, f: dict[str, Any]) -> tuple[NDArray[np.float64], int, dict[str, Any]]:
        """The cloud point a ray picks: (point, index in the view's object_points, ack fields)."""
        radius = f["radius_deg"] or self.pick_radius_deg
        with self._lock:
            cloud, cidx = self._scene.cloud, self._scene.cloud_idx
        pick = pick_on_ray(
            cloud,
            f["origin"],
            f["direction"],
            radius_deg=radius,
            depth_tolerance_m=self.depth_tolerance_m,
        )
        if pick.index is None:
            if not len(cloud):
                near = "the cloud is empty"
            elif math.isnan(pick.nearest_angle_deg):
                near = "no cloud point lies in front of the origin"
            else:
                near = f"the nearest point in front is {pick.nearest_angle_deg:.1f} deg off"
            raise HmdProtocolError(
                "no_hit", f"no cloud point within {radius:g} deg of the ray ({near})"
            )
        p = cloud[pick.index]
        oi = int(cidx[pick.index])
        return p, oi, {"point": p.tolist(), "cloud_index": oi, "angle_deg": pick.angle_deg}

    @staticmethod
    def _crop_edit(msg: ClientMessage) -> CropEdit:
        f = msg.fields
        try:
            if msg.type == "crop_box":
                rotation = np.eye(3) if f["rotation"] is None else f["rotation"]  # optional
                box = segmentation.Box3D(f["center"], f["half_extents"], rotation)
                return CropEdit(box=box, keep_inside=f["keep_inside"])
            cam = segmentation.PinholeCamera(f["K"], f["T_world_camera"], f["width"], f["height"])
            u0, v0, u1, v1 = (float(v) for v in f["rect"])
            return CropEdit(screen_rect=(u0, v0, u1, v1), camera=cam, keep_inside=f["keep_inside"])
        except segmentation.SegmentationError as err:
            raise HmdProtocolError("bad_message", f"{msg.type}: {err}") from None


def live_geom_poses(cell: Any, state: Any) -> Any:
    """The robot geoms' world poses (a one-frame `robot.GeomPoses`) of a `robot.RobotState`
    on ``cell``: MuJoCo forward kinematics of the state's joints (`robot.geom_poses` on a
    one-frame record, the S3 replay's code; the cell's own MjData is untouched)."""
    from scipy.spatial.transform import Rotation

    import robot  # interfaces -> robot is allowed; only needed with a MuJoCo cell

    x, y, z, w = Rotation.from_matrix(np.asarray(state.tcp_rotation, dtype=float)).as_quat()
    qpos = np.array(cell.model.qpos0, dtype=float)
    qpos[cell.ids.qpos] = state.q
    record = robot.ExecutionRecord(
        time_s=np.array([state.time_s], dtype=np.float32),
        qpos=qpos[None].astype(np.float32),
        pad_position=np.asarray(state.tcp_position, dtype=np.float32)[None],
        pad_wxyz=np.array([[w, x, y, z]], dtype=np.float32),
        rate_hz=1.0,
        model=cell.model,
    )
    return robot.geom_poses(record)


def execution_message(record: Any, *, max_frames: int = MAX_EXECUTION_FRAMES) -> dict[str, Any]:
    """The ``execution`` message of a `robot.ExecutionRecord` (docs/HMD.md): at most
    ``max_frames`` evenly spaced frames (first and last kept) of the times, joints, pad pose
    and the robot geoms' world poses (MuJoCo forward kinematics of the recorded joints)."""
    import robot  # interfaces -> robot is allowed; only needed when there is a record

    n = len(record.time_s)
    sub = record.decimated(max_frames)
    poses = robot.geom_poses(sub)
    m, nq = len(sub), int(sub.qpos.shape[1])
    return {
        "type": "execution",
        "n": m,
        "rate_hz": float(record.rate_hz) * (m - 1) / max(n - 1, 1) if m > 1 else 0.0,
        "time_s": encode_f32(sub.time_s),
        "nq": nq,
        "qpos": encode_f32(sub.qpos),
        "pad_position": encode_f32(sub.pad_position),
        "pad_wxyz": encode_f32(sub.pad_wxyz),
        **geom_fields(poses.geoms),
        "geom_position": encode_f32(poses.position),
        "geom_wxyz": encode_f32(poses.wxyz),
    }


def _error(
    code: str,
    text: str,
    msg: ClientMessage | None,
    *,
    rid: str | int | None = None,
    of: str | None = None,
) -> str:
    return dump(
        {
            "type": "error",
            "code": code,
            "message": text,
            "id": rid if msg is None else msg.id,
            "of": of if msg is None else msg.type,
        }
    )


def _http(status: HTTPStatus, content_type: str, body: bytes) -> Response:
    headers = Headers(
        [
            ("Content-Type", content_type),
            ("Content-Length", str(len(body))),
            ("Cache-Control", "no-store"),
            ("Connection", "close"),
        ]
    )
    return Response(status.value, status.phrase, headers, body)
