"""Offscreen rendering of the cell to PNG (``mujoco.Renderer``; EGL, no display needed)."""

from __future__ import annotations

import os

# The GL backend is chosen when mujoco first creates a context; set EGL before that unless
# the caller chose a backend (e.g. osmesa) already.
os.environ.setdefault("MUJOCO_GL", "egl")

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib.image
import mujoco
import numpy as np

from robot._path import check_path
from robot.errors import RobotError
from robot.workcell import WorkCell

if TYPE_CHECKING:  # pragma: no cover - annotations only
    from planning import ToolPath

__all__ = ["render", "render_array"]

MARKER_RGBA = np.array([0.1, 0.9, 0.2, 1.0], dtype=np.float32)
OFF_RGBA = np.array([0.9, 0.2, 0.1, 1.0], dtype=np.float32)


def _camera_id(cell: WorkCell, camera: str | int) -> int:
    if isinstance(camera, int):
        if not 0 <= camera < cell.model.ncam:
            raise RobotError(
                f"camera index {camera} out of range; the cell has {cell.model.ncam} cameras"
            )
        return camera
    cid = mujoco.mj_name2id(cell.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    if cid < 0:
        names = [
            mujoco.mj_id2name(cell.model, mujoco.mjtObj.mjOBJ_CAMERA, i)
            for i in range(cell.model.ncam)
        ]
        raise RobotError(f"unknown camera {camera!r}; known: {', '.join(n for n in names if n)}")
    return int(cid)


def render_array(
    cell: WorkCell,
    *,
    path: ToolPath | None = None,
    width: int = 640,
    height: int = 480,
    camera: str | int = "overview",
    max_markers: int = 2000,
) -> np.ndarray:
    """The cell as an (height, width, 3) uint8 image, the poses of ``path`` (a
    `planning.ToolPath`) drawn as small spheres (green in contact, red off contact) and its
    polyline as lines."""
    if not (isinstance(width, int) and isinstance(height, int) and width > 0 and height > 0):
        raise RobotError(f"width and height must be positive integers; got {width!r} x {height!r}")
    m = cell.model
    if width > m.vis.global_.offwidth or height > m.vis.global_.offheight:
        raise RobotError(
            f"image {width}x{height} exceeds the offscreen buffer {m.vis.global_.offwidth}x{m.vis.global_.offheight}"
        )
    cid = _camera_id(cell, camera)
    mujoco.mj_forward(m, cell.data)
    pos = ic = None
    if path is not None:
        path = check_path(path)
        pos, ic = path.positions, path.in_contact
        step = max(1, len(pos) // max_markers)
        pos, ic = pos[::step], ic[::step]
    try:
        renderer = mujoco.Renderer(
            m, height=height, width=width, max_geom=10000 + 2 * (0 if pos is None else len(pos))
        )
    except Exception as exc:  # mujoco raises FatalError/RuntimeError when no GL context
        raise RobotError(
            f"offscreen rendering needs a GL context; MUJOCO_GL={os.environ.get('MUJOCO_GL')!r} failed "
            f"({exc}). Install libegl1, or set MUJOCO_GL=osmesa (libosmesa6) before importing mujoco"
        ) from exc
    with renderer as r:
        r.update_scene(cell.data, camera=cid)
        if pos is not None and ic is not None:
            scn = r.scene
            eye = np.eye(3).ravel()
            for i, p in enumerate(pos):
                if scn.ngeom >= scn.maxgeom:
                    break
                g = scn.geoms[scn.ngeom]
                mujoco.mjv_initGeom(
                    g,
                    mujoco.mjtGeom.mjGEOM_SPHERE,
                    np.array([0.006, 0, 0]),
                    p,
                    eye,
                    MARKER_RGBA if ic[i] else OFF_RGBA,
                )
                scn.ngeom += 1
                if i + 1 < len(pos) and scn.ngeom < scn.maxgeom:
                    g = scn.geoms[scn.ngeom]
                    mujoco.mjv_initGeom(
                        g,
                        mujoco.mjtGeom.mjGEOM_LINE,
                        np.zeros(3),
                        np.zeros(3),
                        eye,
                        MARKER_RGBA if ic[i] else OFF_RGBA,
                    )
                    mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_LINE, 2.0, p, pos[i + 1])
                    scn.ngeom += 1
        img = r.render()
    return np.asarray(img)


def render(
    cell: WorkCell,
    out_png: str | os.PathLike[str],
    *,
    path: ToolPath | None = None,
    width: int = 640,
    height: int = 480,
    camera: str | int = "overview",
) -> Path:
    """Render the cell (and ``path`` as markers, if given) to ``out_png``; returns the path."""
    img = render_array(cell, path=path, width=width, height=height, camera=camera)
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    matplotlib.image.imsave(out, img)
    return out
