"""The scene the HMD is sent: a view (`interfaces.View`'s fields) as protocol messages.

Holds the device's copy of the cloud (downsampled once per cloud, seeded) so that inlier masks,
picks and revisions refer to the points the device has.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any

import numpy as np
from numpy.typing import NDArray

from interfaces.hmd.actions import accepted_inputs, step_commands
from interfaces.hmd.protocol import encode_f32, encode_mask, encode_u32
from workpieces import as_rng

__all__ = ["Scene", "dump", "geom_fields"]


def dump(obj: dict[str, Any]) -> str:
    """One message as compact JSON text (NaN is refused: JSON has none)."""
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


def _jsonable(x: Any) -> Any:
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {f.name: _jsonable(getattr(x, f.name)) for f in dataclasses.fields(x)}
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    return x


def geom_fields(geoms: Any) -> dict[str, Any]:
    """``geoms`` of a message: each `robot.RobotGeom`'s name, shape, MuJoCo size and RGBA."""
    return {
        "geoms": [
            {"name": g.name, "shape": g.shape, "size": list(g.size), "rgba": list(g.rgba)}
            for g in geoms
        ]
    }


class Scene:
    """Turns views into messages; ``max_points``: the cloud's downsampling bound (``seed``)."""

    def __init__(self, *, max_points: int, seed: int) -> None:
        self.max_points = max_points
        self.seed = seed
        self.accepts: tuple[str, ...] = ("step",)
        self.commands: tuple[str, ...] = ("next", "undo", "clear")
        self.stage: str | None = None
        self.cloud: NDArray[np.float64] = np.zeros((0, 3))
        self.cloud_idx: NDArray[np.int64] = np.zeros(0, dtype=np.int64)
        self.revision = 0
        self._cloud_source: Any = None

    @staticmethod
    def robot_message(state: Any, poses: Any = None, **extra: Any) -> str:
        """The arm's state (a `robot.RobotState`; ``extra``: e.g. the real-time factor) as a
        ``robot`` message; with ``poses`` (a one-frame `robot.GeomPoses`) the version-3 fields
        ``geoms``, ``geom_position`` (g, 3) and ``geom_wxyz`` (g, 4): the arm as MuJoCo draws it."""
        msg = {
            "type": "robot",
            "mode": state.mode,
            "time_s": float(state.time_s),
            "q": np.asarray(state.q, dtype=float).tolist(),
            "tcp": np.asarray(state.tcp_position, dtype=float).tolist(),
            "links": np.asarray(state.link_positions, dtype=float).tolist(),
            **_jsonable(extra),
        }
        if poses is not None:
            msg.update(geom_fields(poses.geoms))
            msg["geom_position"] = encode_f32(np.asarray(poses.position).reshape(-1, 3))
            msg["geom_wxyz"] = encode_f32(np.asarray(poses.wxyz).reshape(-1, 4))
        return dump(msg)

    def messages(self, view: Any) -> list[tuple[str, str]]:
        """(type, text) of every scene message for ``view``, in the protocol's order."""
        self.stage = str(view.stage)
        self.accepts = accepted_inputs(view)
        self.commands = step_commands(view)
        out = [
            (
                "stage",
                dump(
                    {
                        "type": "stage",
                        "stage": self.stage,
                        "accepts": list(self.accepts),
                        "commands": list(self.commands),  # version 2
                        "condition": getattr(getattr(view, "condition", None), "name", None),
                        "message": str(getattr(view, "message", "") or ""),
                    }
                ),
            )
        ]
        obj = getattr(view, "object_points", None)
        if obj is None:
            if self._cloud_source is not None:
                self._cloud_source = None
                self.cloud_idx = np.zeros(0, dtype=np.int64)
                self.cloud = np.zeros((0, 3))
                self.revision += 1
            out.append(("cloud", dump({"type": "cloud", "revision": self.revision, "n": 0})))
        else:
            if obj is not self._cloud_source:
                self.set_cloud(obj)
            out.append(
                (
                    "cloud",
                    dump(
                        {
                            "type": "cloud",
                            "revision": self.revision,
                            "n": len(self.cloud),
                            "frame": "world",
                            "units": "m",
                            "points": encode_f32(self.cloud),
                        }
                    ),
                )
            )
        mask = getattr(view, "inlier_mask", None)
        inl: dict[str, Any] = {"type": "inliers", "revision": self.revision, "mask": None}
        if mask is not None and len(self.cloud_idx):
            m = np.asarray(mask, dtype=bool)[self.cloud_idx]
            inl.update(n=len(m), count=int(m.sum()), mask=encode_mask(m))
        out.append(("inliers", dump(inl)))
        cp = np.asarray(getattr(view, "contact_points", np.zeros((0, 3))), dtype=float)
        out.append(("contacts", dump({"type": "contacts", "points": cp.reshape(-1, 3).tolist()})))
        model = getattr(view, "model", None)
        out.append(
            (
                "model",
                dump(
                    {
                        "type": "model",
                        "primitive": model,
                        "params": None
                        if model is None
                        else _jsonable(getattr(view, "model_params", None)),
                    }
                ),
            )
        )
        surf = getattr(view, "surface", None)
        mesh: dict[str, Any] = {"type": "mesh", "kind": "surface", "nv": 0, "nt": 0}
        if surf is not None:
            v = np.asarray(surf.vertices, dtype=float)
            t = np.asarray(surf.triangles)
            mesh.update(nv=len(v), nt=len(t), vertices=encode_f32(v), triangles=encode_u32(t))
        out.append(("mesh", dump(mesh)))
        path = getattr(view, "path", None)
        pm: dict[str, Any] = {"type": "path", "n": 0}
        if path is not None:
            pos = np.asarray(path.positions, dtype=float)
            pm.update(
                n=len(pos),
                positions=encode_f32(pos),
                normals=encode_f32(np.asarray(path.normals, dtype=float)),
                in_contact=encode_mask(np.asarray(path.in_contact, dtype=bool)),
            )
        out.append(("path", dump(pm)))
        return out

    def set_cloud(self, obj: Any) -> None:
        """Downsample a new cloud (seeded) and bump the revision."""
        pts = np.asarray(obj, dtype=float).reshape(-1, 3)
        n = len(pts)
        if n > self.max_points:
            rng = as_rng(self.seed)
            idx = np.sort(rng.choice(n, self.max_points, replace=False))
        else:
            idx = np.arange(n)
        self._cloud_source = obj
        self.cloud_idx = idx.astype(np.int64)
        self.cloud = pts[idx]
        self.revision += 1
