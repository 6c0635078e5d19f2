"""The HMD bridge's message schema (version 3; version 1 and 2 clients are served too): JSON
text frames over one WebSocket. Version 2 adds the ``execution`` message (the validation's
recorded states, for replaying the arm) and the step commands ``approve`` / ``reject`` (S3);
version 3 adds the live arm's geoms to the ``robot`` message (``geoms``, ``geom_position``,
``geom_wxyz``: the arm as MuJoCo draws it, not a polyline).

Every message is a JSON object with a ``type``. Arrays travel as base64 of little-endian
float32 (points, vertices: ``(n, 3)`` row-major, world frame, metres) or uint32 (triangles), and
boolean masks as base64 of ``numpy.packbits(mask, bitorder="little")``. The full schema, with an
example of every message, is docs/HMD.md; this module holds the one definition both the server
and the reference client use: the names, the codecs and the parser of client messages.
"""

from __future__ import annotations

import base64
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "CLIENT_TYPES",
    "ERROR_CODES",
    "PROTOCOL",
    "SERVER_TYPES",
    "STEP_COMMANDS",
    "SUPPORTED_VERSIONS",
    "V2_STEP_COMMANDS",
    "VERSION",
    "ClientMessage",
    "HmdProtocolError",
    "browser_definitions",
    "decode_f32",
    "decode_mask",
    "decode_u32",
    "encode_f32",
    "encode_mask",
    "encode_u32",
    "parse_client_message",
    "protocol_js",
]

PROTOCOL = "surfstudy-hmd"
VERSION = 3
#: the versions a client may say in hello; the connection then speaks that version
SUPPORTED_VERSIONS = (1, 2, 3)
#: messages the server sends
SERVER_TYPES = (
    "hello",
    "stage",
    "cloud",
    "inliers",
    "contacts",
    "model",
    "mesh",
    "path",
    "robot",
    "execution",  # version 2
    "ack",
    "error",
)
#: messages a client may send (``hello`` first, and only first)
CLIENT_TYPES = ("hello", "pick_ray", "pick_points", "crop_box", "crop_rect", "step", "guide")
STEP_COMMANDS = ("next", "undo", "clear", "approve", "reject")
#: step commands that need version 2 (S3: approve or reject the validated path in the headset)
V2_STEP_COMMANDS = ("approve", "reject")
#: error codes of ``error`` messages: what went wrong, so a client can react without parsing text
ERROR_CODES = (
    "bad_json",  # the frame is not a JSON object
    "bad_message",  # a field is missing, of the wrong kind or out of range
    "unknown_type",  # ``type`` is not one of CLIENT_TYPES
    "unauthorized",  # no token, a wrong token, or hello missing: the connection is closed
    "unsupported_version",  # the client speaks another protocol version: closed
    "not_accepted",  # the condition or the current stage does not allow this input
    "no_hit",  # the ray passes no cloud point within the angular radius
    "rejected",  # the session refused the input (the message says why)
)
MAX_PICK_POINTS = 100
MAX_PRESS_N = 100.0
MAX_RADIUS_DEG = 10.0


def browser_definitions() -> dict[str, Any]:
    """The protocol's names and limits for a browser client (the HMD emulator page), from
    this module's one definition: the page says the version it was given and checks what it
    sends against the same lists the server parses with."""
    return {
        "protocol": PROTOCOL,
        "version": VERSION,
        "supported_versions": list(SUPPORTED_VERSIONS),
        "server_types": list(SERVER_TYPES),
        "client_types": list(CLIENT_TYPES),
        "step_commands": list(STEP_COMMANDS),
        "v2_step_commands": list(V2_STEP_COMMANDS),
        "error_codes": list(ERROR_CODES),
        "max_pick_points": MAX_PICK_POINTS,
        "max_press_n": MAX_PRESS_N,
        "max_radius_deg": MAX_RADIUS_DEG,
    }


def protocol_js() -> str:
    """`browser_definitions` as a script (``/hmd/protocol.js``): ``window.SURFSTUDY_HMD``."""
    text = json.dumps(browser_definitions(), indent=1)
    return f"// generated from interfaces/hmd/protocol.py\nwindow.SURFSTUDY_HMD = Object.freeze({text});\n"


class HmdProtocolError(ValueError):
    """A client message that breaks the schema: ``code`` (one of ERROR_CODES), the text, and
    the request's ``id`` and ``type`` when they could be read (echoed in the error message)."""

    def __init__(
        self, code: str, message: str, *, id: str | int | None = None, of: str | None = None
    ) -> None:
        super().__init__(message)
        self.code = code
        self.id = id
        self.of = of


# -- codecs ---------------------------------------------------------------------------------
def encode_f32(array: ArrayLike) -> str:
    """base64 of the array as little-endian float32, row-major."""
    return base64.b64encode(np.ascontiguousarray(array, dtype="<f4").tobytes()).decode("ascii")


def decode_f32(text: str, shape: tuple[int, ...]) -> NDArray[np.float32]:
    return _decode(text, "<f4", shape)


def encode_u32(array: ArrayLike) -> str:
    """base64 of the array as little-endian uint32, row-major (triangle indices)."""
    return base64.b64encode(np.ascontiguousarray(array, dtype="<u4").tobytes()).decode("ascii")


def decode_u32(text: str, shape: tuple[int, ...]) -> NDArray[np.uint32]:
    return _decode(text, "<u4", shape)


def encode_mask(mask: ArrayLike) -> str:
    """base64 of ``numpy.packbits(mask, bitorder="little")``: bit i of byte i // 8 is point i."""
    bits = np.packbits(np.asarray(mask, dtype=bool), bitorder="little")
    return base64.b64encode(bits.tobytes()).decode("ascii")


def decode_mask(text: str, n: int) -> NDArray[np.bool_]:
    raw = np.frombuffer(base64.b64decode(text), dtype=np.uint8)
    if len(raw) != (n + 7) // 8:
        raise HmdProtocolError("bad_message", f"mask of {n} points needs {(n + 7) // 8} bytes")
    return np.unpackbits(raw, bitorder="little")[:n].astype(bool)


def _decode(text: str, dtype: str, shape: tuple[int, ...]) -> Any:
    out = np.frombuffer(base64.b64decode(text), dtype=dtype)
    if out.size != math.prod(shape):
        raise HmdProtocolError(
            "bad_message", f"array of shape {shape} needs {math.prod(shape)} values; got {out.size}"
        )
    return out.reshape(shape)


# -- client messages ------------------------------------------------------------------------
@dataclass(frozen=True)
class ClientMessage:
    """A parsed client message: ``type``, the request ``id`` (echoed in ack / error, may be
    None) and the checked fields (arrays as float64 numpy arrays)."""

    type: str
    id: str | int | None
    fields: dict[str, Any]


def parse_client_message(text: str | bytes) -> ClientMessage:
    """Parse and check one client frame; HmdProtocolError (code, text) when it breaks the schema."""
    if isinstance(text, bytes):
        raise HmdProtocolError("bad_json", "frames must be JSON text, not binary")
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as err:
        raise HmdProtocolError("bad_json", f"the frame is not valid JSON: {err.msg}") from None
    if not isinstance(obj, dict):
        raise HmdProtocolError(
            "bad_json", f"a message must be a JSON object; got {type(obj).__name__}"
        )
    kind = obj.get("type")
    mid = obj.get("id")
    if mid is not None and (isinstance(mid, bool) or not isinstance(mid, str | int)):
        raise HmdProtocolError("bad_message", f"{kind}.id must be a string or an integer")
    if kind not in CLIENT_TYPES:
        raise HmdProtocolError(
            "unknown_type",
            f"unknown message type {kind!r}; accepted: {', '.join(CLIENT_TYPES)}",
            id=mid,
        )
    try:
        fields = _FIELDS[kind](kind, obj)
    except HmdProtocolError as err:
        err.id, err.of = mid, kind
        raise
    return ClientMessage(kind, mid, fields)


def _vec(kind: str, obj: dict[str, Any], key: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
    if key not in obj:
        raise HmdProtocolError("bad_message", f"{kind}.{key} is missing")
    try:
        v = np.asarray(obj[key], dtype=float)
    except (TypeError, ValueError):
        raise HmdProtocolError(
            "bad_message", f"{kind}.{key} must be numbers of shape {list(shape)}"
        ) from None
    if v.shape != shape or not np.isfinite(v).all():
        raise HmdProtocolError(
            "bad_message",
            f"{kind}.{key} must be finite numbers of shape {list(shape)}; got shape {list(v.shape)}",
        )
    return v


def _flag(kind: str, obj: dict[str, Any], key: str) -> bool:
    v = obj.get(key, False)
    if not isinstance(v, bool):
        raise HmdProtocolError("bad_message", f"{kind}.{key} must be true or false; got {v!r}")
    return v


def _hello(kind: str, obj: dict[str, Any]) -> dict[str, Any]:
    if obj.get("protocol") != PROTOCOL:
        raise HmdProtocolError(
            "bad_message", f"hello.protocol must be {PROTOCOL!r}; got {obj.get('protocol')!r}"
        )
    version = obj.get("version")
    if isinstance(version, bool) or not isinstance(version, int):
        raise HmdProtocolError("bad_message", f"hello.version must be an integer; got {version!r}")
    token = obj.get("token")
    if token is not None and not isinstance(token, str):
        raise HmdProtocolError("bad_message", "hello.token must be a string")
    client = obj.get("client", "")
    return {"version": version, "token": token, "client": str(client)[:100]}


def _pick_ray(kind: str, obj: dict[str, Any]) -> dict[str, Any]:
    origin = _vec(kind, obj, "origin", (3,))
    direction = _vec(kind, obj, "direction", (3,))
    norm = float(np.linalg.norm(direction))
    if norm < 1e-9:
        raise HmdProtocolError("bad_message", "pick_ray.direction must be non-zero")
    radius = obj.get("radius_deg")
    if radius is not None:
        if isinstance(radius, bool) or not isinstance(radius, int | float):
            raise HmdProtocolError("bad_message", "pick_ray.radius_deg must be a number")
        if not 0 < radius <= MAX_RADIUS_DEG:
            raise HmdProtocolError(
                "bad_message",
                f"pick_ray.radius_deg must be in (0, {MAX_RADIUS_DEG:g}]; got {radius}",
            )
        radius = float(radius)
    return {"origin": origin, "direction": direction / norm, "radius_deg": radius}


def _pick_points(kind: str, obj: dict[str, Any]) -> dict[str, Any]:
    pts = obj.get("points")
    n = len(pts) if isinstance(pts, list) else 0
    if not 1 <= n <= MAX_PICK_POINTS:
        raise HmdProtocolError(
            "bad_message",
            f"pick_points.points must be a list of 1..{MAX_PICK_POINTS} [x, y, z] points",
        )
    return {"points": _vec(kind, obj, "points", (n, 3))}


def _crop_box(kind: str, obj: dict[str, Any]) -> dict[str, Any]:
    half = _vec(kind, obj, "half_extents", (3,))
    if (half <= 0).any():
        raise HmdProtocolError("bad_message", "crop_box.half_extents must all be > 0 m")
    rotation = _vec(kind, obj, "rotation", (3, 3)) if "rotation" in obj else None
    return {
        "center": _vec(kind, obj, "center", (3,)),
        "half_extents": half,
        "rotation": rotation,
        "keep_inside": _flag(kind, obj, "keep_inside"),
    }


def _crop_rect(kind: str, obj: dict[str, Any]) -> dict[str, Any]:
    cam = obj.get("camera")
    if not isinstance(cam, dict):
        raise HmdProtocolError(
            "bad_message", "crop_rect.camera must be an object {K, T_world_camera, width, height}"
        )
    size = {}
    for key in ("width", "height"):
        v = cam.get(key)
        if isinstance(v, bool) or not isinstance(v, int) or v <= 0:
            raise HmdProtocolError(
                "bad_message", f"crop_rect.camera.{key} must be a positive integer; got {v!r}"
            )
        size[key] = v
    rect = _vec(kind, obj, "rect", (4,))
    u0, v0, u1, v1 = rect.tolist()
    if not (0 <= u0 < u1 <= size["width"] and 0 <= v0 < v1 <= size["height"]):
        raise HmdProtocolError(
            "bad_message",
            f"crop_rect.rect must be [u_min, v_min, u_max, v_max] pixels with "
            f"0 <= u_min < u_max <= {size['width']} and 0 <= v_min < v_max <= {size['height']}; "
            f"got {rect.tolist()}",
        )
    return {
        "rect": rect,
        "K": _vec("crop_rect.camera", cam, "K", (3, 3)),
        "T_world_camera": _vec("crop_rect.camera", cam, "T_world_camera", (4, 4)),
        **size,
        "keep_inside": _flag(kind, obj, "keep_inside"),
    }


def _step(kind: str, obj: dict[str, Any]) -> dict[str, Any]:
    cmd = obj.get("command")
    if cmd not in STEP_COMMANDS:
        raise HmdProtocolError(
            "bad_message", f"step.command must be one of {', '.join(STEP_COMMANDS)}; got {cmd!r}"
        )
    return {"command": cmd}


def _guide(kind: str, obj: dict[str, Any]) -> dict[str, Any]:
    release = _flag(kind, obj, "release")
    has_target, has_ray = "target" in obj, "origin" in obj or "direction" in obj
    if release == (has_target or has_ray) or (has_target and has_ray):
        raise HmdProtocolError(
            "bad_message",
            "guide needs exactly one of: target [x, y, z], a ray (origin, direction), release: true",
        )
    press = obj.get("press_force_n", 0.0)
    if (
        isinstance(press, bool)
        or not isinstance(press, int | float)
        or not 0 <= press <= MAX_PRESS_N
    ):
        raise HmdProtocolError(
            "bad_message",
            f"guide.press_force_n must be a force in [0, {MAX_PRESS_N:g}] N; got {press!r}",
        )
    out: dict[str, Any] = {"release": release, "press_force_n": float(press), "target": None}
    out["ray"] = _pick_ray(kind, obj) if has_ray else None
    if has_target:
        out["target"] = _vec(kind, obj, "target", (3,))
    return out


_FIELDS = {
    "hello": _hello,
    "pick_ray": _pick_ray,
    "pick_points": _pick_points,
    "crop_box": _crop_box,
    "crop_rect": _crop_rect,
    "step": _step,
    "guide": _guide,
}
