"""Reference client of the HMD bridge protocol (docs/HMD.md), in Python.

What an HMD app does, without the device: connect, say hello with the token, keep the scene the
server sends (cloud, inliers, contacts, model, surface mesh, path, stage) and send picks, crops
and step commands. The tests drive the server through it; a device implementer can read it as
the protocol's executable description.
"""

from __future__ import annotations

import itertools
import json
import time
import urllib.parse
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from websockets.sync.client import ClientConnection, connect

from interfaces.hmd.protocol import (
    PROTOCOL,
    VERSION,
    decode_f32,
    decode_mask,
    decode_u32,
)

__all__ = ["HmdClient"]


#: the largest server message accepted: a study surface's ``mesh`` (e.g. the chair at the
#: default Poisson depth, ~1.9 MB) is over websockets' default 1 MiB
MAX_FRAME_BYTES = 64 * 2**20


class HmdClient:
    """One connection to an `HmdServer`; the scene it has received so far in attributes.

    ``token_in_url``: send the token as ``?token=`` in the URL instead of in ``hello``.
    """

    def __init__(
        self,
        url: str,
        token: str | None,
        *,
        token_in_url: bool = False,
        version: int = VERSION,
        timeout_s: float = 10.0,
    ) -> None:
        self.timeout_s = timeout_s
        if token_in_url and token is not None:
            url = f"{url}?token={urllib.parse.quote(token)}"
        self._ws: ClientConnection = connect(
            url, open_timeout=timeout_s, compression=None, max_size=MAX_FRAME_BYTES
        )
        self._ids = itertools.count(1)
        self.hello: dict[str, Any] | None = None
        self.stage: str | None = None
        self.accepts: tuple[str, ...] = ()
        self.cloud: NDArray[np.float32] = np.zeros((0, 3), dtype=np.float32)
        self.cloud_revision = -1
        self.inliers: NDArray[np.bool_] | None = None
        self.contacts: NDArray[np.float64] = np.zeros((0, 3))
        self.model: dict[str, Any] | None = None
        self.mesh: tuple[NDArray[np.float32], NDArray[np.uint32]] | None = None
        self.path: dict[str, NDArray[Any]] | None = None
        #: the validation's replay (version 2 ``execution``): time_s, qpos, pad_position,
        #: pad_wxyz, geom_position (n, g, 3), geom_wxyz (n, g, 4) and geoms (their shapes)
        self.execution: dict[str, Any] | None = None
        self.commands: tuple[str, ...] = ()  # the step commands allowed now (version 2)
        self.log: list[dict[str, Any]] = []
        hello: dict[str, Any] = {"type": "hello", "protocol": PROTOCOL, "version": version}
        if token is not None and not token_in_url:
            hello["token"] = token
        self.send(hello)
        first = self.recv()
        if first["type"] == "hello":
            self.hello = first

    # -- plumbing ---------------------------------------------------------------------------
    def close(self) -> None:
        self._ws.close()

    def __enter__(self) -> HmdClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def close_code(self) -> int | None:
        return self._ws.close_code

    def send(self, message: dict[str, Any]) -> None:
        self._ws.send(json.dumps(message))

    def send_raw(self, text: str) -> None:
        self._ws.send(text)

    def recv(self, timeout_s: float | None = None) -> dict[str, Any]:
        """The next message, applied to the client's scene."""
        msg: dict[str, Any] = json.loads(
            self._ws.recv(timeout=self.timeout_s if timeout_s is None else timeout_s)
        )
        self._apply(msg)
        self.log.append(msg)
        return msg

    def wait_for(
        self, kind: str, *, timeout_s: float | None = None, **match: Any
    ) -> dict[str, Any]:
        """Receive until a message of type ``kind`` whose fields equal ``match`` arrives."""
        limit = time.monotonic() + (self.timeout_s if timeout_s is None else timeout_s)
        while True:
            left = limit - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no {kind} message {match or ''} within the timeout")
            msg = self.recv(left)
            if msg["type"] == kind and all(msg.get(k) == v for k, v in match.items()):
                return msg

    def request(self, message: dict[str, Any]) -> dict[str, Any]:
        """Send a request with a fresh id and return its ``ack`` or ``error``."""
        rid = next(self._ids)
        self.send({**message, "id": rid})
        limit = time.monotonic() + self.timeout_s
        while True:
            msg = self.recv(max(1e-3, limit - time.monotonic()))
            if msg["type"] in ("ack", "error") and msg.get("id") == rid:
                return msg

    # -- requests ---------------------------------------------------------------------------
    def pick_ray(
        self, origin: ArrayLike, direction: ArrayLike, *, radius_deg: float | None = None
    ) -> dict[str, Any]:
        msg: dict[str, Any] = {
            "type": "pick_ray",
            "origin": np.asarray(origin, dtype=float).tolist(),
            "direction": np.asarray(direction, dtype=float).tolist(),
        }
        if radius_deg is not None:
            msg["radius_deg"] = radius_deg
        return self.request(msg)

    def pick_points(self, points: ArrayLike) -> dict[str, Any]:
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        return self.request({"type": "pick_points", "points": pts.tolist()})

    def crop_box(
        self,
        center: ArrayLike,
        half_extents: ArrayLike,
        *,
        rotation: ArrayLike | None = None,
        keep_inside: bool = False,
    ) -> dict[str, Any]:
        msg: dict[str, Any] = {
            "type": "crop_box",
            "center": np.asarray(center, dtype=float).tolist(),
            "half_extents": np.asarray(half_extents, dtype=float).tolist(),
            "keep_inside": keep_inside,
        }
        if rotation is not None:
            msg["rotation"] = np.asarray(rotation, dtype=float).tolist()
        return self.request(msg)

    def crop_rect(
        self, rect: ArrayLike, camera: Any, *, keep_inside: bool = False
    ) -> dict[str, Any]:
        """``camera``: a `segmentation.PinholeCamera` (the HMD's view when the rectangle was drawn)."""
        return self.request(
            {
                "type": "crop_rect",
                "rect": np.asarray(rect, dtype=float).tolist(),
                "camera": {
                    "K": np.asarray(camera.intrinsics).tolist(),
                    "T_world_camera": np.asarray(camera.T_world_camera).tolist(),
                    "width": int(camera.width),
                    "height": int(camera.height),
                },
                "keep_inside": keep_inside,
            }
        )

    def step(self, command: str) -> dict[str, Any]:
        return self.request({"type": "step", "command": command})

    def approve(self) -> dict[str, Any]:
        """S3: approve the validated path (version 2; only when the display is the HMD)."""
        return self.step("approve")

    def reject(self) -> dict[str, Any]:
        """S3: reject the path and edit again (version 2)."""
        return self.step("reject")

    # -- scene ------------------------------------------------------------------------------
    def _apply(self, msg: dict[str, Any]) -> None:
        kind = msg.get("type")
        if kind == "stage":
            self.stage = msg["stage"]
            self.accepts = tuple(msg["accepts"])
            self.commands = tuple(msg.get("commands", ()))
        elif kind == "cloud":
            n = int(msg["n"])
            self.cloud = (
                decode_f32(msg["points"], (n, 3)) if n else np.zeros((0, 3), dtype=np.float32)
            )
            self.cloud_revision = int(msg["revision"])
        elif kind == "inliers":
            self.inliers = None if msg["mask"] is None else decode_mask(msg["mask"], msg["n"])
        elif kind == "contacts":
            self.contacts = np.asarray(msg["points"], dtype=float).reshape(-1, 3)
        elif kind == "model":
            self.model = None if msg["primitive"] is None else msg
        elif kind == "mesh":
            nv, nt = int(msg["nv"]), int(msg["nt"])
            self.mesh = (
                (decode_f32(msg["vertices"], (nv, 3)), decode_u32(msg["triangles"], (nt, 3)))
                if nv
                else None
            )
        elif kind == "execution":
            self.execution = _execution(msg)
        elif kind == "path":
            n = int(msg["n"])
            self.path = (
                {
                    "positions": decode_f32(msg["positions"], (n, 3)),
                    "normals": decode_f32(msg["normals"], (n, 3)),
                    "in_contact": decode_mask(msg["in_contact"], n),
                }
                if n
                else None
            )


def _execution(msg: dict[str, Any]) -> dict[str, Any] | None:
    n = int(msg["n"])
    if not n:
        return None
    g, nq = len(msg["geoms"]), int(msg["nq"])
    return {
        "rate_hz": float(msg["rate_hz"]),
        "time_s": decode_f32(msg["time_s"], (n,)),
        "qpos": decode_f32(msg["qpos"], (n, nq)),
        "pad_position": decode_f32(msg["pad_position"], (n, 3)),
        "pad_wxyz": decode_f32(msg["pad_wxyz"], (n, 4)),
        "geoms": msg["geoms"],
        "geom_position": decode_f32(msg["geom_position"], (n, g, 3)),
        "geom_wxyz": decode_f32(msg["geom_wxyz"], (n, g, 4)),
    }
