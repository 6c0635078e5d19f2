"""Coverage planning: minimum-area rectangle, raster passes along its long side, projection onto the surface model, tool poses.

    path = planning.raster_path(surface_points, tool_radius=0.0625, overlap=0.2,
                                boundary=None | [outer (L, 3), hole, ...], model=None | Model)
    cov = planning.coverage(path, sample_points, target_mask, tool_radius=0.0625,
                            area_per_point_m2=a, normals=None)

The policies (region and pieces, spacing, edges, holes, fill passes, moves between passes)
are documented in `planning.raster`; the path metrics in `planning.metrics`; keep-out
detection in `planning.obstacles`; how much of the region the pad can reach at all, and why
the rest is lost, in `planning.reach` (``planning.pad_reach(path.room)``); the coverage measure in `planning.coverage`; the pose
layout in `planning.toolpath.ToolPath`; the planned feed on curved surfaces in
`planning.feed`. Every bad input raises `PlanningError` (a
ValueError); a region the pad has no room in raises `RegionTooSmallError` with its figures.
"""

from planning.coverage import Coverage, coverage
from planning.errors import PlanningError, RegionTooSmallError
from planning.feed import curvature_feed, segment_curvatures
from planning.frame import PlaneFrame, fit_plane_frame
from planning.metrics import DroppedRegion, PathMetrics
from planning.obstacles import find_obstacle_parts, find_obstacles, own_surface
from planning.raster import MIN_PIECE_FOOTPRINT_FRACTION, raster_path
from planning.reach import CAUSES, PadRoom, Reach, pad_reach
from planning.rectangle import Rectangle, canonical_sign, min_area_rectangle
from planning.toolpath import MOVE_KINDS, ToolPath
from planning.walls import WALL_CLEARANCE_M, robust_edge

__all__ = [
    "CAUSES",
    "MIN_PIECE_FOOTPRINT_FRACTION",
    "MOVE_KINDS",
    "WALL_CLEARANCE_M",
    "Coverage",
    "DroppedRegion",
    "PadRoom",
    "PathMetrics",
    "PlaneFrame",
    "PlanningError",
    "Reach",
    "Rectangle",
    "RegionTooSmallError",
    "ToolPath",
    "canonical_sign",
    "coverage",
    "curvature_feed",
    "find_obstacle_parts",
    "find_obstacles",
    "fit_plane_frame",
    "min_area_rectangle",
    "own_surface",
    "pad_reach",
    "raster_path",
    "robust_edge",
    "segment_curvatures",
]
