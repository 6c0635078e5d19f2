"""Keep-out points: what stands proud of the surface next to the region the pad must not touch.

A flat sanding pad cannot pass over something standing proud of the surface (the box's corner
protectors stand 2 cm above its top): such points are keep-out points for `raster_path`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from planning.errors import PlanningError
from planning.frame import fit_plane_frame
from workpieces import as_points

__all__ = ["OBSTACLE_MAX_HEIGHT_M", "OBSTACLE_NEIGHBOURS", "OBSTACLE_RADIUS_M", "find_obstacles"]

#: Points higher than this above the surface are out of the pad's way (metres).
OBSTACLE_MAX_HEIGHT_M = 0.3
#: An obstacle point needs at least this many obstacle points (itself included) ...
OBSTACLE_NEIGHBOURS = 4
#: ... within this distance (metres): isolated noise points are not obstacles.
OBSTACLE_RADIUS_M = 0.02
#: The points checked lie within tool radius plus this margin of the surface (metres).
OBSTACLE_MARGIN_M = 0.02


def find_obstacles(
    object_points: ArrayLike,
    surface: Any,
    *,
    tool_radius: float,
    min_height_m: float,
    ignore: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Object points that stand proud of `surface` next to it, (P, 3).

    A point counts when it lies within tool_radius + 2 cm of a surface vertex, at least
    `min_height_m` and at most 0.3 m above its closest surface point (measured along that
    point's normal on the tool side, the side the planner's outward normal points to, and
    along that outward normal), and has
    at least three such neighbours within 2 cm (or 2.5 median point spacings of the cloud,
    if larger). Measuring against the closest surface point,
    not a fitted model, keeps a surface that simply curves on beyond the crop (the chair's
    seat) from counting.

    Args:
        object_points: (N, 3) the environment cloud, metres.
        surface: the edited surface: ``.vertices`` (V, 3) and ``project(points) -> (points,
            normals)`` (a `segmentation.SurfaceMesh`).
        tool_radius: pad radius, metres.
        min_height_m: lowest height above the surface that counts (above the sensor noise).
        ignore: optional (N,) bool mask of points never to count (the surface's own inliers).
    """
    pts_all = as_points(object_points, "object_points", error=PlanningError)
    if getattr(surface, "vertices", None) is None:
        raise PlanningError("surface must have vertices (V, 3) (a segmentation.SurfaceMesh)")
    vertices = as_points(surface.vertices, "surface.vertices", error=PlanningError)
    if not callable(getattr(surface, "project", None)):
        raise PlanningError("surface must have project(points) -> (points, normals)")
    if not (np.isfinite(tool_radius) and tool_radius > 0):
        raise PlanningError(f"tool_radius must be > 0 m; got {tool_radius!r}")
    if not (np.isfinite(min_height_m) and 0 < min_height_m < OBSTACLE_MAX_HEIGHT_M):
        raise PlanningError(
            f"min_height_m must be in (0, {OBSTACLE_MAX_HEIGHT_M}) m; got {min_height_m!r}"
        )
    skip = np.zeros(len(pts_all), dtype=bool)
    if ignore is not None:
        skip = np.asarray(ignore, dtype=bool)
        if skip.shape != (len(pts_all),):
            raise PlanningError(
                f"ignore must be a bool mask of shape ({len(pts_all)},); got {skip.shape}"
            )
    outward = fit_plane_frame(vertices).normal
    # k = 1 queries with an upper bound: memory grows with N, never N².
    dist, _ = cKDTree(vertices).query(pts_all, distance_upper_bound=tool_radius + OBSTACLE_MARGIN_M)
    near = np.flatnonzero(np.isfinite(dist) & ~skip)
    if len(near) == 0:
        return np.empty((0, 3))
    pts = pts_all[near]
    closest, normals = surface.project(pts)
    normals = normals * np.sign(normals @ outward)[:, None]
    h = np.einsum("ij,ij->i", pts - closest, normals)
    # Above the surface along the region's outward normal too: next to a curved region (a
    # dome), what lies beyond its rim is below it, though on the tool side of the rim's
    # tilted normal.
    up = (pts - closest) @ outward
    cand = pts[(h >= min_height_m) & (h <= OBSTACLE_MAX_HEIGHT_M) & (up >= min_height_m)]
    if len(cand) < OBSTACLE_NEIGHBOURS:
        return np.empty((0, 3))
    # The cluster radius grows with the cloud's spacing (a sparse HMD map has ~1.75 cm
    # between points): at least 2 cm, at least 2.5 median point spacings.
    tree = cKDTree(pts_all)
    sample = pts_all[:: max(1, len(pts_all) // 1000)]
    d, _ = tree.query(sample, k=2)
    radius = max(OBSTACLE_RADIUS_M, 2.5 * float(np.median(d[:, 1])))
    # return_length counts without building the neighbour lists (bounded memory).
    counts = cKDTree(cand).query_ball_point(cand, radius, return_length=True)
    return cand[np.asarray(counts) >= OBSTACLE_NEIGHBOURS]
