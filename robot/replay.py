"""Replaying an `ExecutionRecord`: the robot's geoms, their shapes and their world poses per frame.

A viewer (the tablet's S3 step, the HMD) draws the arm the validation ran, not a marker on the
path: `robot_geoms` says which geoms make the robot (links, sensor, sander, pad) and their
shapes; `geom_poses` runs MuJoCo forward kinematics (``mj_kinematics``) on each recorded
``qpos`` once and returns every frame's world poses of those geoms.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from robot.errors import RobotError
from robot.report import ExecutionRecord, even_frames

__all__ = ["GeomPoses", "RobotGeom", "geom_poses", "robot_geoms"]

#: the MuJoCo geom types a viewer can draw from their size (mjtGeom values)
_SHAPES = {
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
}


@dataclass(frozen=True)
class RobotGeom:
    """One geom of the robot: MuJoCo id and name, ``shape`` ("sphere", "capsule", "cylinder",
    "box"), MuJoCo's ``size`` (radius / half-lengths along the geom's z, metres), RGBA 0..1."""

    id: int
    name: str
    shape: str
    size: tuple[float, float, float]
    rgba: tuple[float, float, float, float]


@dataclass(frozen=True, eq=False)
class GeomPoses:
    """World poses of ``geoms`` at every frame of a record: ``position`` (m, g, 3) and
    ``wxyz`` (m, g, 4), float32; frame i is at ``time_s[i]``."""

    geoms: tuple[RobotGeom, ...]
    time_s: NDArray[np.float32]
    position: NDArray[np.float32]
    wxyz: NDArray[np.float32]


def _model(record: ExecutionRecord, model: Any) -> Any:
    m = record.model if model is None else model
    if m is None:
        raise RobotError("the record carries no MjModel; pass the cell's model (cell.model)")
    if record.qpos.ndim != 2 or record.qpos.shape[1] != m.nq:
        raise RobotError(
            f"the record's qpos has shape {list(record.qpos.shape)}; the model needs (m, {m.nq})"
        )
    return m


def robot_geoms(model: Any) -> tuple[RobotGeom, ...]:
    """The geoms of the bodies below the world body (the arm, its flange sensor, the tool), of
    the shapes a viewer can draw; in geom order."""
    out = []
    for g in range(model.ngeom):
        shape = _SHAPES.get(int(model.geom_type[g]))
        if model.geom_bodyid[g] == 0 or shape is None:
            continue
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
        size = model.geom_size[g]
        rgba = model.geom_rgba[g]
        out.append(
            RobotGeom(
                g,
                name,
                shape,
                (float(size[0]), float(size[1]), float(size[2])),
                (float(rgba[0]), float(rgba[1]), float(rgba[2]), float(rgba[3])),
            )
        )
    return tuple(out)


def geom_poses(
    record: ExecutionRecord, model: Any = None, *, max_frames: int | None = None
) -> GeomPoses:
    """The robot geoms' world poses at the record's frames (every frame, or ``max_frames``
    evenly spaced ones including the last) by forward kinematics of the recorded ``qpos``.

    ``model``: the cell's MjModel, default the one the record carries. Costs one
    ``mj_kinematics`` per frame (~10 µs) on a scratch MjData: the cell's state is untouched.
    """
    m = _model(record, model)
    n = len(record.time_s)
    if max_frames is not None and max_frames < 1:
        raise RobotError(f"max_frames must be >= 1 or None; got {max_frames!r}")
    frames = np.arange(n) if max_frames is None else even_frames(n, max_frames)
    geoms = robot_geoms(m)
    ids = np.array([g.id for g in geoms], dtype=int)
    d = mujoco.MjData(m)
    pos = np.zeros((len(frames), len(ids), 3))
    mat = np.zeros((len(frames), len(ids), 9))
    for j, i in enumerate(frames):
        d.qpos[:] = record.qpos[i]
        mujoco.mj_kinematics(m, d)
        pos[j] = d.geom_xpos[ids]
        mat[j] = d.geom_xmat[ids]
    quat = np.zeros((len(frames), len(ids), 4))
    flat_q, flat_m = quat.reshape(-1, 4), mat.reshape(-1, 9)
    for k in range(len(flat_q)):
        mujoco.mju_mat2Quat(flat_q[k], flat_m[k])
    return GeomPoses(
        geoms,
        record.time_s[frames],
        pos.astype(np.float32),
        quat.astype(np.float32),
    )
