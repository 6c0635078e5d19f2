"""Where the tool's body would touch what stands proud of the surface: keep-out by the tool stack.

The planner keeps the pad's footprint (radius r, in the region's plane) from keep-out points.
Above the pad the tool goes on: the sander body, the flange F/T sensor (wider than a Ø50 mm
pad) and the arm's last link, all along the tool axis, which follows the surface normal. On a
curved region next to a taller part (the test object's dome between the block and the
freeform part) the tilted stack leans over the neighbour while the pad is still clear of it:
the sander touched the block in every validated run. This module finds the pad positions
where any cylinder of the stack, on the axis along that position's normal, comes within a
margin of a keep-out point, so the planner can keep the tool centre out of them too.

Two ways: `body_blocked` answers yes or no per pad position, and the planner keeps out of
every grid cell that a blocked answer could reach (with half a cell's diagonal of slack:
up to 1.1 + 1.6 mm at the walls' pitch, about the walls' clearance itself). `stack_distance`
gives the smallest distance from the points to the stack (a continuous field), and
`body_keep_out` contours it at the margin between the grid nodes (`planning.walls.level_set`),
so the blocked area beside a wall ends within a tenth of a millimetre of where the stack
would come within the margin (session 6: the slope's strip by the block shrank from 3-6 mm
to what the clearance asks).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from shapely.geometry.base import BaseGeometry

from planning.checks import check_grid
from planning.walls import level_set

__all__ = ["BODY_CELLS_PER_RADIUS", "body_blocked", "body_keep_out", "stack_distance"]

#: Grid pitch of the check: the pad radius divided by this.
BODY_CELLS_PER_RADIUS = 8.0


def body_blocked(
    uv: NDArray[np.float64],
    lift: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
    keep_out: NDArray[np.float64],
    cylinders: Sequence[tuple[float, float, float]],
    margin_m: float,
) -> NDArray[np.bool_]:
    """(Q,) True where a pad centred at plane point ``uv`` (Q, 2) would bring the tool stack
    within ``margin_m`` of a ``keep_out`` point (P, 3).

    ``lift`` puts plane points on the surface: (Q, 2) -> (points (Q, 3), outward unit normals
    (Q, 3)). ``cylinders`` are (radius, start, end) along the outward normal from the pad
    face, metres: the stack above the pad (the pad itself is kept out in the plane by the
    planner). A keep-out point at axial height h in [start, end] and radial distance rho from
    the axis blocks when rho <= radius + margin.
    """
    uv = np.atleast_2d(np.asarray(uv, dtype=float))
    blocked = np.zeros(len(uv), dtype=bool)
    ko = np.asarray(keep_out, dtype=float)
    if len(uv) == 0 or len(ko) == 0 or not cylinders:
        return blocked
    p, n = lift(uv)
    tree = cKDTree(ko)
    for radius, start, end in cylinders:
        mid = p + 0.5 * (start + end) * n
        reach = float(np.hypot(0.5 * (end - start), radius + margin_m))
        for k, idx in enumerate(tree.query_ball_point(mid, r=reach)):
            if blocked[k] or not idx:
                continue
            d = ko[idx] - p[k]
            h = d @ n[k]
            rho = np.linalg.norm(d - h[:, None] * n[k], axis=1)
            blocked[k] = bool(((h >= start) & (h <= end) & (rho <= radius + margin_m)).any())
    return blocked


def stack_distance(
    uv: NDArray[np.float64],
    lift: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
    points: NDArray[np.float64],
    cylinders: Sequence[tuple[float, float, float]],
    cap_m: float,
) -> NDArray[np.float64]:
    """(Q,) the smallest distance from any of ``points`` (P, 3) to the tool stack of a pad
    centred at plane point ``uv`` (Q, 2): the solid ``cylinders`` (radius, start, end) along
    the outward normal from the pad face (see `body_blocked`; ``lift`` as there); negative
    inside a cylinder. Values above ``cap_m`` are given as ``cap_m`` (the true distance is at
    least that): only points within ``cap_m`` of a cylinder are looked at."""
    uv = np.atleast_2d(np.asarray(uv, dtype=float))
    out = np.full(len(uv), float(cap_m))
    pts = np.asarray(points, dtype=float)
    if len(uv) == 0 or len(pts) == 0 or not cylinders:
        return out
    p, n = lift(uv)
    tree = cKDTree(pts)
    for radius, start, end in cylinders:
        mid = p + 0.5 * (start + end) * n
        reach = float(np.hypot(0.5 * (end - start), radius)) + cap_m
        for k, idx in enumerate(tree.query_ball_point(mid, r=reach)):
            if not idx:
                continue
            d = pts[idx] - p[k]
            h = d @ n[k]
            rho = np.linalg.norm(d - h[:, None] * n[k], axis=1)
            dr = rho - radius
            dh = np.maximum(start - h, h - end)
            outside = np.hypot(np.maximum(dr, 0.0), np.maximum(dh, 0.0))
            dist = np.where((dr > 0.0) | (dh > 0.0), outside, np.maximum(dr, dh))
            out[k] = min(out[k], float(dist.min()))
    return out


#: The stack's distance field is computed this many grid pitches beyond the margin (its
#: slope in the pad's position can exceed 1 where the stack tilts with a curved surface).
_STACK_CAP_PITCHES = 6.0


def body_keep_out(
    bounds: tuple[float, float, float, float],
    to_plane: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    lift: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
    points: NDArray[np.float64],
    cylinders: Sequence[tuple[float, float, float]],
    margin_m: float,
    pitch_m: float,
) -> BaseGeometry:
    """The pad centres within ``bounds`` (x0, y0, x1, y1, plane frame) where the tool stack
    comes within ``margin_m`` of one of ``points`` (P, 3): `stack_distance` on a grid of
    pitch ``pitch_m``, contoured at the margin (raised by pitch² / the narrowest cylinder's
    radius, which covers the straight contour between nodes). ``to_plane`` maps (P, 3)
    world points to the plane frame (u, v, w)."""
    x0, y0, x1, y1 = bounds
    cap = margin_m + _STACK_CAP_PITCHES * pitch_m
    nx = int(np.ceil((x1 - x0) / pitch_m)) + 3
    ny = int(np.ceil((y1 - y0) / pitch_m)) + 3
    check_grid((nx, ny), pitch_m, "the tool-stack clearance check")
    origin = np.array([x0 - pitch_m, y0 - pitch_m])
    gi, gj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    nodes = origin + pitch_m * np.column_stack([gi.ravel(), gj.ravel()])
    field = np.full(len(nodes), cap)
    cyl = list(cylinders)
    # a point within cap of the stack is within hypot(end, radius) + cap of the pad centre,
    # in space and so in the plane
    reach = max(float(np.hypot(b, r)) for r, _, b in cyl) + cap
    flat = cKDTree(to_plane(np.asarray(points, dtype=float))[:, :2])
    near, _ = flat.query(nodes, distance_upper_bound=reach)
    check = np.flatnonzero(np.isfinite(near))
    if len(check):
        field[check] = stack_distance(nodes[check], lift, points, cyl, cap)
    tol = pitch_m**2 / min(r for r, _, _ in cyl)
    return level_set(field.reshape(nx, ny), origin, pitch_m, margin_m + tol)
