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

The executed tool axis is not exactly the planned normal: where the surface turns the tool,
the compliant arm lags it. On the dome (R 6 cm, at its curvature feed) the executed axis
deviated from the planned one by median 1.6 deg, 99th percentile 4.0-4.1 deg (demonstrated
seeds 0 and 1, 696 in-contact frames), which moves the sander 6 cm up the axis by up to 4 mm:
with the walls' 2 mm the sander touched the block. On the flat slope it deviated 1.2 deg at
most, on the freeform part (curvature up to ~14 /m) 2.5 deg at the 99th percentile, 2.9 at
most (sampled seed 0). So the lag grows with how fast the surface turns: the stack is kept
clear of every axis within a tilt of the surface's turn over `STACK_AXIS_LAG_M` (the normal a
few millimetres back along the path: 4.2 mm is the dome's 99th percentile, 4 deg x 6 cm), at
most `STACK_MAX_TILT_RAD`. A flat region keeps the plain check.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from shapely.geometry.base import BaseGeometry

from planning.checks import check_grid
from planning.errors import PlanningError
from planning.walls import level_set

__all__ = [
    "BODY_CELLS_PER_RADIUS",
    "STACK_AXIS_LAG_M",
    "STACK_MAX_TILT_RAD",
    "body_blocked",
    "body_keep_out",
    "lag_tilt",
    "stack_distance",
]

Lift = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]

#: Grid pitch of the check: the pad radius divided by this.
BODY_CELLS_PER_RADIUS = 8.0
#: The executed tool axis stays within the surface's turn over this arc of the planned one
#: (the dome's 99th percentile, 4 deg at R 6 cm; see the module docstring).
STACK_AXIS_LAG_M = 0.0042
#: ... and within this (the 99th percentile on the dome, which turns the tool at the arm's
#: turn limit: planning.curvature_feed slows the feed where a surface turns faster).
STACK_MAX_TILT_RAD = math.radians(4.0)
#: Grid pitch of the surface's turn (`lag_tilt`), metres.
TILT_GRID_M = 0.01


def body_blocked(
    uv: NDArray[np.float64],
    lift: Lift,
    keep_out: NDArray[np.float64],
    cylinders: Sequence[tuple[float, float, float]],
    margin_m: float,
    tilt_rad: float | NDArray[np.float64] = 0.0,
) -> NDArray[np.bool_]:
    """(Q,) True where a pad centred at plane point ``uv`` (Q, 2) would bring the tool stack
    within ``margin_m`` of a ``keep_out`` point (P, 3).

    ``lift`` puts plane points on the surface: (Q, 2) -> (points (Q, 3), outward unit normals
    (Q, 3)). ``cylinders`` are (radius, start, end) along the outward normal from the pad
    face, metres: the stack above the pad (the pad itself is kept out in the plane by the
    planner). A keep-out point at axial height h in [start, end] and radial distance rho from
    the axis blocks when rho <= radius + margin. With ``tilt_rad`` t (one, or (Q,) per pad
    centre, e.g. from `lag_tilt`) the stack clears every axis tilted up to t about the pad
    centre: the point blocks when rho <= radius + margin + h sin t, h within [start, end]
    widened by (radius + margin) sin t (first order in t, on the safe side).
    """
    uv = np.atleast_2d(np.asarray(uv, dtype=float))
    blocked = np.zeros(len(uv), dtype=bool)
    ko = np.asarray(keep_out, dtype=float)
    if len(uv) == 0 or len(ko) == 0 or not cylinders:
        return blocked
    tilt = np.broadcast_to(np.asarray(tilt_rad, dtype=float), (len(uv),))
    bad = ~(np.isfinite(tilt) & (tilt >= 0.0) & (tilt < math.pi / 4))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise PlanningError(f"tilt_rad must be in [0, pi/4) rad; got {tilt[k]} at row {k}")
    p, n = lift(uv)
    sin_t = np.sin(tilt)
    s_max = float(sin_t.max())
    tree = cKDTree(ko)
    for radius, start, end in cylinders:
        widen = (radius + margin_m) * s_max
        mid = p + 0.5 * (start + end) * n
        reach = float(np.hypot(0.5 * (end - start) + widen, radius + margin_m + end * s_max))
        for k, idx in enumerate(tree.query_ball_point(mid, r=reach)):
            if blocked[k] or not idx:
                continue
            d = ko[idx] - p[k]
            h = d @ n[k]
            rho = np.linalg.norm(d - h[:, None] * n[k], axis=1)
            w = (radius + margin_m) * sin_t[k]
            room = radius + margin_m + np.maximum(h, 0.0) * sin_t[k]
            blocked[k] = bool(((h >= start - w) & (h <= end + w) & (rho <= room)).any())
    return blocked


def lag_tilt(
    lift: Lift,
    bounds: tuple[float, float, float, float],
    axis_lag_m: float = STACK_AXIS_LAG_M,
    max_tilt_rad: float = STACK_MAX_TILT_RAD,
) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
    """The tilt by which the executed axis may lag the planned one, per plane point:
    min(max_tilt_rad, kappa * axis_lag_m), kappa how fast the lifted normal turns there (rad
    per metre on the surface, the largest to one of the four neighbours of the nearest node
    of a grid of pitch `TILT_GRID_M` over ``bounds`` (x0, y0, x1, y1); nodes are lifted
    when first asked for, once). A plane gives 0."""
    if not (math.isfinite(axis_lag_m) and axis_lag_m >= 0.0):
        raise PlanningError(f"axis_lag_m must be a finite length >= 0 m; got {axis_lag_m}")
    if not (math.isfinite(max_tilt_rad) and 0.0 <= max_tilt_rad < math.pi / 4):
        raise PlanningError(f"max_tilt_rad must be in [0, pi/4) rad; got {max_tilt_rad}")
    x0, y0, x1, y1 = bounds
    nx = max(2, math.ceil((x1 - x0) / TILT_GRID_M) + 1)
    ny = max(2, math.ceil((y1 - y0) / TILT_GRID_M) + 1)
    origin = np.array([x0, y0])
    p = np.zeros((nx, ny, 3))
    n = np.zeros((nx, ny, 3))
    lifted = np.zeros((nx, ny), dtype=bool)
    steps = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]])

    def at(q: NDArray[np.float64]) -> NDArray[np.float64]:
        ij = np.rint((np.atleast_2d(q) - origin) / TILT_GRID_M).astype(int)
        ij = np.clip(ij, 0, [nx - 1, ny - 1])
        nb = np.clip(ij[:, None, :] + steps, 0, [nx - 1, ny - 1])  # (Q, 4, 2)
        need = np.unique(np.vstack([ij, nb.reshape(-1, 2)]), axis=0)
        need = need[~lifted[need[:, 0], need[:, 1]]]
        if len(need):
            pp, nn = lift(origin + need * TILT_GRID_M)
            p[need[:, 0], need[:, 1]], n[need[:, 0], need[:, 1]] = pp, nn
            lifted[need[:, 0], need[:, 1]] = True
        p0, n0 = p[ij[:, 0], ij[:, 1]][:, None], n[ij[:, 0], ij[:, 1]][:, None]
        p1, n1 = p[nb[..., 0], nb[..., 1]], n[nb[..., 0], nb[..., 1]]
        cos = np.clip(np.sum(n0 * n1, axis=-1), -1.0, 1.0)
        gap = np.linalg.norm(p1 - p0, axis=-1)
        turn = np.where(gap > 1e-9, np.arccos(cos) / np.maximum(gap, 1e-9), 0.0).max(axis=1)
        return np.minimum(max_tilt_rad, axis_lag_m * turn)

    return at


def stack_distance(
    uv: NDArray[np.float64],
    lift: Lift,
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
    lift: Lift,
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
