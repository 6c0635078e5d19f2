"""MJCF of the workpiece parts: boxes, height fields (grid chosen from curvature), convex caps."""

from __future__ import annotations

import math

import numpy as np

from robot.errors import RobotError
from workpieces import BoxPart, HeightFieldPart, Part, SphereCapPart

__all__ = ["ENV_GEOM", "HFIELD_CHORD_TOL_M", "HFIELD_MAX_RES_M", "fmt", "part_xml"]

# Height-field grid of the MuJoCo geometry. MuJoCo collides a convex geom with every
# height-field prism under it, so the grid sets the collision cost (the 125 mm pad over a 5 mm
# grid is ~1250 prism tests a step). The grid is chosen per part as the coarsest spacing whose
# chord error h²·κ/8 (κ the largest curvature of the top) stays below HFIELD_CHORD_TOL_M,
# between the part's own resolution and HFIELD_MAX_RES_M (chair: κ ≈ 2 1/m → h ≈ 45 mm).
HFIELD_CHORD_TOL_M = 0.0005
HFIELD_MAX_RES_M = 0.05

#: Contact attributes of every environment geom (table and workpiece parts).
ENV_GEOM = 'contype="1" conaffinity="6" condim="3" friction="0.5 0.005 0.0001"'


def fmt(x: float) -> str:
    """A number as MJCF text, 12 significant digits."""
    return f"{float(x):.12g}"


def _heights(part: HeightFieldPart, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    gx, gy = np.meshgrid(xs, ys)  # rows along y, columns along x (MuJoCo's hfield layout)
    z = np.asarray(part.height(gx, gy), dtype=float)
    if z.shape != gx.shape:
        raise RobotError(
            f"height field part {part.name!r}: height(x, y) on a {gx.shape} grid returned shape "
            f"{z.shape}; it must be vectorised (same shape as its inputs)"
        )
    return z


def _hfield_spacing(part: HeightFieldPart) -> float:
    """Grid spacing for a height-field part from its curvature (see HFIELD_CHORD_TOL_M)."""
    cx, cy = (float(v) for v in part.center_xy)
    sx, sy = (float(v) for v in part.size_xy)
    h0 = float(part.resolution_m)
    xs = np.linspace(cx - sx / 2, cx + sx / 2, max(3, math.ceil(sx / h0) + 1))
    ys = np.linspace(cy - sy / 2, cy + sy / 2, max(3, math.ceil(sy / h0) + 1))
    z = _heights(part, xs, ys)
    zxx = np.diff(z, 2, axis=1) / (xs[1] - xs[0]) ** 2
    zyy = np.diff(z, 2, axis=0) / (ys[1] - ys[0]) ** 2
    kappa = max(float(np.abs(zxx).max()), float(np.abs(zyy).max()), 1e-9)
    h = math.sqrt(8.0 * HFIELD_CHORD_TOL_M / kappa)
    return float(np.clip(h, h0, HFIELD_MAX_RES_M))


_RGBA = 'rgba="0.76 0.6 0.42 1"'

PartXml = tuple[str, str, dict[str, np.ndarray]]


def _box_xml(part: BoxPart, idx: int) -> PartXml:
    c = np.asarray(part.center, dtype=float)
    s = np.asarray(part.size, dtype=float) / 2.0
    return (
        "",
        f'<geom name="wp_{idx}_{part.name}" type="box" pos="{fmt(c[0])} {fmt(c[1])} {fmt(c[2])}" '
        f'size="{fmt(s[0])} {fmt(s[1])} {fmt(s[2])}" euler="0 0 {fmt(part.yaw_rad)}" {_RGBA} {ENV_GEOM}/>',
        {},
    )


def _hfield_xml(part: HeightFieldPart, idx: int) -> PartXml:
    cx, cy = (float(v) for v in part.center_xy)
    sx, sy = (float(v) for v in part.size_xy)
    res = _hfield_spacing(part)
    ncol = max(2, math.ceil(sx / res) + 1)
    nrow = max(2, math.ceil(sy / res) + 1)
    xs = np.linspace(cx - sx / 2, cx + sx / 2, ncol)
    ys = np.linspace(cy - sy / 2, cy + sy / 2, nrow)
    z = _heights(part, xs, ys)
    zmin, zmax = float(z.min()), float(z.max())
    elev = max(zmax - zmin, 1e-6)
    depth = max(zmin - float(part.base_z), 1e-3)
    data = ((z - zmin) / elev).ravel()
    hname = f"hf_{idx}_{part.name}"
    return (
        f'<hfield name="{hname}" nrow="{nrow}" ncol="{ncol}" '
        f'size="{fmt(sx / 2)} {fmt(sy / 2)} {fmt(elev)} {fmt(depth)}"/>',
        f'<geom name="wp_{idx}_{part.name}" type="hfield" hfield="{hname}" '
        f'pos="{fmt(cx)} {fmt(cy)} {fmt(zmin)}" {_RGBA} {ENV_GEOM}/>',
        {hname: data},
    )


def _cap_xml(part: SphereCapPart, idx: int) -> PartXml:
    # Convex, so MuJoCo's convex-hull collision of a mesh is exact here.
    v = np.vstack([np.asarray(part.face_mesh(f)[0], dtype=float) for f in part.faces])
    mname = f"mesh_{idx}_{part.name}"
    verts = " ".join(fmt(x) for x in v.ravel())
    return (
        f'<mesh name="{mname}" vertex="{verts}"/>',
        f'<geom name="wp_{idx}_{part.name}" type="mesh" mesh="{mname}" {_RGBA} {ENV_GEOM}/>',
        {},
    )


def part_xml(part: Part, idx: int) -> PartXml:
    """(asset xml, geom xml, hfield data to fill after compiling) of one workpiece part.

    Dispatches on the part's class: BoxPart -> box geom, HeightFieldPart -> height field,
    SphereCapPart -> convex mesh; any other Part is a RobotError naming the supported ones.
    """
    if isinstance(part, BoxPart):
        return _box_xml(part, idx)
    if isinstance(part, HeightFieldPart):
        return _hfield_xml(part, idx)
    if isinstance(part, SphereCapPart):
        return _cap_xml(part, idx)
    raise RobotError(
        f"workpiece part {getattr(part, 'name', idx)!r} has unsupported type "
        f"{type(part).__name__}; the cell supports BoxPart, HeightFieldPart, SphereCapPart"
    )
