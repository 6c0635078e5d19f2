"""Raster coverage paths: passes along the long side of the minimum-area rectangle.

Method (paper, section "Mixed Reality Interface"; Schneyer et al. 2023): grid-based raster
passes with one constant processing direction, parallel to the longest side of the smallest
bounding rectangle of the region, so passes are long and turns are few.

Policies (all in the 2-D frame of the region's best-fit plane, see `planning.frame`):

- **Region.** Boundary loops are combined by the even-odd rule (a point is in the region when
  it lies inside an odd number of loops), so loops need no roles: several pieces with their
  holes, a "hole" outside every outer loop, a self-intersecting loop (shapely `make_valid`)
  and an open chain (closed by a straight line) all give a valid region; each repair is noted
  in `ToolPath.notes`. Without loops the region is the outline of the points.
- **Pieces.** Each separate piece is planned on its own (its own minimum-area rectangle) and
  the pieces are joined by lifts, largest first, then always the nearest. Pieces smaller than
  `min_piece_area_m2` (default 5 % of the pad's footprint) and pieces too narrow for the pad
  are left out and listed in `ToolPath.dropped_pieces` with their areas; only when no piece
  can be planned does `RegionTooSmallError` say how wide the region is (its largest inscribed
  circle) and how wide it must be.
- **Spacing.** The raster lines are evenly spaced, at most ``s = 2 * tool_radius * (1 -
  overlap)`` apart: the fewest lines with equal gaps <= s from ``e_edge`` inside the near edge
  to ``e_edge`` inside the far edge (below), so neighbouring footprints overlap by at least
  ``2 * tool_radius * overlap``.
- **Edge policy.** The footprint may overrun the outer outline by ``v = edge_overrun_m``
  (default ``tool_radius * overlap``; 0 keeps the footprint inside the outline). The tool
  centre stays at least ``e = tool_radius - v`` inside the outline (with the default,
  ``e = tool_radius * (1 - overlap) = s / 2``): along the passes, a pass ends ``e`` before the
  outline, so its footprint reaches ``v`` beyond it; or nearer, where the footprints of two
  neighbouring pass ends would leave a scallop at the outline between them (no turn joins
  every pair of ends): out to ``sqrt(tool_radius² - (gap / 2)²)`` from the outline, where
  the two discs meet on it, but no nearer than the soft room's ``tool_radius - 1.5 v``
  (`planning.passes.extend_row_ends`). Across the raster direction the first and
  last lines lie ``e_edge = tool_radius - v / 2`` inside the edges, so edge passes overrun the
  near and far edges by ``v / 2`` (or further in, to where the room for the tool centre is
  whole along them, `planning.room.Room.span`: a bulge of the outline sets its bounds). The outline that bounds the tool centre is smoothed first
  (a closing by 2 v, then an opening by v: crop noise along a straight rim neither cuts
  passes short nor shifts the lines). Passes are cut only where the room left with the
  smaller inset ``max(0, tool_radius - 1.5 v)`` is cut (by a hole, a keep-out point or a real
  notch), so small wiggles do not split a pass. A region narrower than ``2 e_edge`` gets one
  pass down its middle; one narrower than ``2 e`` is too small. The overrun is what
  `coverage` reports as off-target area.
- **Holes** are excluded regions: the footprint may not enter them, so the tool centre keeps
  ``tool_radius`` away from every hole, also one that touches the rim (a notch). Holes inside
  the region smaller than the pad's footprint are passed over (the pad spans them; they are
  mostly gaps in the data), with a note. `keep_out` points (e.g. what stands proud of the
  surface, see `planning.obstacles`) are kept out by ``tool_radius + keep_out_margin_m``. A
  pass cut by a hole or keep-out becomes several segments, visited along the line; the tool
  lifts between them.
- **Fill passes.** Where the room is notched (e.g. between the box's corner protectors), a
  strip between a pass and an edge can stay uncovered. Uncovered pieces larger than 5 % of a
  footprint get an extra pass parallel to the others, on the best of three lines through the
  room next to the piece, when it sands at least 10 % new area under its footprint. Before
  them, contour passes (`planning.fill.contour_passes`): where the lines leave a strip at the
  rim (a dent of the outline moved the edge line in, pass ends short of a notch), the tool
  centre follows the boundary of the room along it, so the pad's edge runs along the rim.
- **Order.** The regular lines are visited boustrophedon: in order across the raster
  direction, the first along ``+direction``, each next one entered at its end nearer to where
  the previous one ended. Each fill pass (and each contour pass, whole) is inserted where it
  adds the least travel.
- **Moves between passes** stay on the surface only when short (at most 1.5 s, a step to the
  neighbouring line) and the straight connection keeps the footprint out of holes and
  keep-out points and overruns the outline by at most ``2 v``; else the tool lifts to
  `approach_height_m` above the surface and comes down at the next pass. So no move in contact
  runs diagonally across the region. Where the straight move between two neighbouring pass
  ends would leave the room (a wall or keep-out beside the ends) it follows the room's
  boundary instead, when that is at most 1.15 times as long; and the pair of ends at either
  end of the tour that no turn joins gets such a move too, starting or ending the tour, where
  it sands a scallop (`planning.passes.end_links`; the other unjoined pairs would cost a step
  there and back).
- **Resampling.** Every pass is resampled uniformly along its arc length on the surface
  (spacing <= `point_spacing_m`) and every point is put on the surface (see
  `planning.surface`). The tool axis of each pose is the normal of the plane fitted to the
  surface under the pad's footprint (a disc of points put on the surface, `planning.pad_normals`): what a flat pad rests
  on, steady where a reconstructed mesh's point normals jitter by degrees.
- **Metrics.** `ToolPath.metrics` (`planning.metrics.PathMetrics`) reports passes against the
  ideal, the gaps between neighbouring lines, lines run twice, the share sanded more than
  once and contact length against area / spacing.

The steps live next to this module: the tie-break direction in `planning.direction`, the
passes in `planning.passes` (room in `planning.room`, fill passes in `planning.fill`), the
resampling in `planning.resample` and the pose tangents in `planning.tangents`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree
from shapely.geometry import LineString, Polygon
from shapely.geometry.base import BaseGeometry

from planning.checks import check_grid
from planning.clearance import (
    BODY_CELLS_PER_RADIUS,
    STACK_MAX_TILT_RAD,
    body_blocked,
    body_keep_out,
    lag_tilt,
)
from planning.direction import prefer_direction
from planning.errors import PlanningError, RegionTooSmallError
from planning.frame import PlaneFrame, fit_plane_frame
from planning.metrics import DroppedRegion, PathMetrics, line_metrics
from planning.pad_normals import footprint_normals
from planning.passes import RowPlan, order_segments, plan_rows
from planning.reach import PadRoom
from planning.rectangle import Rectangle, canonical_sign, min_area_rectangle
from planning.region import (
    SLIVER_AREA_M2,
    Region2D,
    _mask_polygon,
    keep_out_shape,
    pieces_from_boundary,
    polygon_from_points,
    split_pieces,
)
from planning.resample import resample_segments
from planning.room import SurfaceInset, surface_inset
from planning.surface import SurfaceProjector, check_model, project_with_model
from planning.tangents import tangents as pose_tangents
from planning.toolpath import APPROACH, LIFT, PASS, RETRACT, TRANSITION, ToolPath
from planning.walls import WALL_CLEARANCE_M, PadTilt, robust_edge, wall_keep_out
from workpieces import as_points

__all__ = ["MIN_PIECE_FOOTPRINT_FRACTION", "raster_path"]

#: A move between passes stays on the surface only when at most this many spacings long
#: (a step to the neighbouring line); a longer one would sand a diagonal across the region.
LINK_MAX_SPACINGS = 1.5
#: The tool stack's distance field beside walls is sampled this many nodes per pad radius
#: and contoured between them (`planning.clearance.body_keep_out`; 1.6 mm for the 50 mm pad).
WALL_BODY_CELLS_PER_RADIUS = 16.0
#: A grid finer than BODY_CELLS_PER_RADIUS checks its cells only within this many coarse
#: cells of a coarse cell that is free with the fine grid's slack; deeper in, the coarse
#: check's slack (a coarse and a fine half diagonal, 3.3 mm for the Ø50 mm pad) cannot free
#: a cell.
FINE_BAND_COARSE_CELLS = 2.0
#: Pieces of region smaller than this fraction of the pad's footprint are dropped (reported).
MIN_PIECE_FOOTPRINT_FRACTION = 0.05


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise PlanningError(f"{name} must be a finite number > 0; got {value}")
    return value


def _check_points(surface_points: ArrayLike) -> NDArray[np.float64]:
    return as_points(surface_points, "surface_points", min_rows=3, error=PlanningError)


def raster_path(
    surface_points: ArrayLike,
    *,
    tool_radius: float = 0.0625,
    overlap: float = 0.2,
    boundary: Sequence[ArrayLike] | None = None,
    model: Any = None,
    feed_m_s: float = 0.05,
    point_spacing_m: float | None = None,
    approach_height_m: float = 0.05,
    surface_normals: ArrayLike | None = None,
    keep_out: ArrayLike | None = None,
    edge_overrun_m: float | None = None,
    min_piece_area_m2: float | None = None,
    keep_out_margin_m: float = 0.006,
    tool_body: Sequence[tuple[float, float, float]] | None = None,
    body_clear_of: ArrayLike | None = None,
    walls: ArrayLike | None = None,
    wall_clearance_m: float = WALL_CLEARANCE_M,
    body_clear_of_walls: ArrayLike | None = None,
) -> ToolPath:
    """Plan a raster coverage path over a surface region.

    Args:
        surface_points: (M, 3) points of the region, metres, world frame.
        tool_radius: pad radius, metres (default Ø 125 mm).
        overlap: fraction of the footprint diameter shared by neighbouring passes, [0, 1).
        boundary: optional ``[outer_loop (L, 3), hole_loop, ...]`` closed loops (first point
            optionally repeated); without it the region is the outline of the points.
        model: optional surface with ``project(points) -> (points, normals)`` (a segmentation
            Model or SurfaceMesh); without it, a local plane fit of `surface_points`.
        feed_m_s: feed rate for the path's duration, m/s.
        point_spacing_m: largest distance between poses along a pass (default tool_radius / 5).
        approach_height_m: height of the approach, retract and lift poses above the surface.
        surface_normals: optional (M, 3) outward normals of the points; only their mean is used,
            to orient the tool axis (default: see `planning.frame.outward_normal`).
        keep_out: optional (P, 3) points the tool footprint may not touch (e.g. samples of
            excluded regions next to the target, such as the box's corner protectors); the
            tool centre keeps tool_radius from each of them, measured in the region's plane.
        edge_overrun_m: how far the footprint may reach beyond the outer outline (default
            tool_radius * overlap; 0 keeps it inside, e.g. when the outline borders an excluded
            region that is not given as a hole or keep-out points).
        keep_out_margin_m: extra clearance of the footprint from keep-out points (default
            6 mm: sensor noise on the obstacle's points and the tolerance with which a
            validation attributes a contact to an excluded region).
        min_piece_area_m2: separate pieces of the region smaller than this are left out and
            reported in `ToolPath.dropped_pieces` (default 5 % of the pad's footprint).
        tool_body: optional (radius, start, end) cylinders of the tool stack above the pad,
            metres along the outward normal from the pad face (sander body, F/T sensor, last
            link): with `keep_out`, the tool centre also keeps out of where the stack, tilted
            with the surface normal, would come within keep_out_margin_m of a keep-out point
            (`planning.clearance`).
        body_clear_of: optional (B, 3) points the tool stack must clear (default: the
            keep-out points), e.g. everything scanned that is not the region's surface: a
            taller neighbouring part the stack leans over may lie beyond the keep-out search.
        walls: optional (W, 3) points the footprint may not touch that are no excluded region
            (a wall of the workpiece rising beside the region): the tool centre keeps
            tool_radius + wall_clearance_m from their robust edge in the region's plane
            (`planning.walls.robust_edge`), not keep_out_margin_m from each noisy point.
        wall_clearance_m: the footprint's clearance from the walls' robust edge (default
            3 mm), in [0, tool_radius]; the tool stack clears the walls (at their robust
            edge) and `body_clear_of_walls` by as much.
        body_clear_of_walls: optional (C, 3) further points the tool stack must clear by
            wall_clearance_m rather than keep_out_margin_m (the scanned workpiece beyond the
            region that is no excluded region and no wall point).

    Returns:
        The `ToolPath`; the policies are in this module's docstring.
    """
    pts = _check_points(surface_points)
    tool_radius = _positive("tool_radius", tool_radius)
    overlap = float(overlap)
    if not (np.isfinite(overlap) and 0.0 <= overlap < 1.0):
        raise PlanningError(f"overlap must be in [0, 1); got {overlap}")
    feed_m_s = _positive("feed_m_s", feed_m_s)
    approach_height_m = _positive("approach_height_m", approach_height_m)
    spacing_pose = _positive(
        "point_spacing_m", tool_radius / 5.0 if point_spacing_m is None else point_spacing_m
    )
    normals_in = None
    if surface_normals is not None:
        normals_in = as_points(surface_normals, "surface_normals", error=PlanningError)
        if normals_in.shape != pts.shape:
            raise PlanningError(
                f"surface_normals must have the shape of surface_points {pts.shape}; "
                f"got {normals_in.shape}"
            )
    overrun = tool_radius * overlap if edge_overrun_m is None else float(edge_overrun_m)
    if not (np.isfinite(overrun) and 0.0 <= overrun <= tool_radius):
        raise PlanningError(
            f"edge_overrun_m must be in [0, tool_radius = {tool_radius}] m; got {edge_overrun_m}"
        )
    if not (np.isfinite(keep_out_margin_m) and 0.0 <= keep_out_margin_m <= tool_radius):
        raise PlanningError(
            f"keep_out_margin_m must be in [0, tool_radius = {tool_radius}] m; got "
            f"{keep_out_margin_m}"
        )
    if not (np.isfinite(wall_clearance_m) and 0.0 <= wall_clearance_m <= tool_radius):
        raise PlanningError(
            f"wall_clearance_m must be in [0, tool_radius = {tool_radius}] m; got "
            f"{wall_clearance_m}"
        )
    keep_out_pts = None
    if keep_out is not None:
        keep_out_pts = as_points(keep_out, "keep_out", error=PlanningError)
    wall_pts = None
    if walls is not None:
        wall_pts = as_points(walls, "walls", error=PlanningError)
    if model is not None:
        check_model(model)

    frame = fit_plane_frame(pts, normals_in)
    uv = frame.to_plane(pts)[:, :2]
    if frame.spread[1] <= 1e-6 * max(frame.spread[0], 1e-300):
        raise PlanningError(
            "region too small for one pass: surface_points are collinear (no extent across "
            "a line), so the region has no area"
        )
    notes: tuple[str, ...] = ()
    if boundary is None:
        region = polygon_from_points(uv)
        pieces = split_pieces(region.area_shape, min_area=SLIVER_AREA_M2)
    else:
        pieces, notes = pieces_from_boundary(boundary, frame)
    spacing = 2.0 * tool_radius * (1.0 - overlap)
    min_area = (
        MIN_PIECE_FOOTPRINT_FRACTION * np.pi * tool_radius**2
        if min_piece_area_m2 is None
        else float(min_piece_area_m2)
    )
    _check_size(pieces, spacing, spacing_pose)
    footprint = np.pi * tool_radius**2
    pieces, filled = _fill_small_holes(pieces, footprint)
    if filled:
        notes = (
            *notes,
            f"{filled} holes inside the region smaller than the pad's footprint "
            f"({footprint * 1e4:.3g} cm²) are passed over (the pad spans them)",
        )
    keep_out_geom = None
    if keep_out_pts is not None and len(keep_out_pts):
        keep_out_geom = keep_out_shape(
            frame.to_plane(keep_out_pts)[:, :2], tool_radius + keep_out_margin_m
        )
    parts: dict[str, BaseGeometry | None] = {"keep_out": keep_out_geom}  # for `PadRoom`
    stack_clearance = keep_out_margin_m
    # The walls moved back to their robust edge in the plane (a frayed edge would decide
    # alone): the footprint and, on a fine grid, the tool stack keep the wall clearance from
    # them; the further points the stack clears by as much as they are, on the coarse grid
    # (they are many, and farther from where the pad works).
    wall_edge = None
    if wall_pts is not None and len(wall_pts):
        w_uvw = frame.to_plane(wall_pts)
        w_uvw[:, :2] = robust_edge(w_uvw[:, :2])
        within = shapely.union_all([p.area_shape for p in pieces]).bounds
        tilt = _pad_tilt(frame, pts, model, tool_radius, tool_body, within)
        wall_geom = wall_keep_out(w_uvw[:, :2], tool_radius + wall_clearance_m, within, tilt=tilt)
        parts["wall"] = wall_geom
        keep_out_geom = wall_geom if keep_out_geom is None else keep_out_geom.union(wall_geom)
        wall_edge = frame.to_world(w_uvw)
    extra = None
    if body_clear_of_walls is not None:
        extra = as_points(body_clear_of_walls, "body_clear_of_walls", error=PlanningError)
    clear_of = keep_out_pts
    if body_clear_of is not None:
        clear_of = as_points(body_clear_of, "body_clear_of", error=PlanningError)
    if tool_body:
        cyl = _cylinders(tool_body)
        if clear_of is not None and len(clear_of):
            body = _body_keep_out(
                pieces, frame, pts, model, clear_of, cyl, tool_radius, keep_out_margin_m
            )
            if body is not None:
                keep_out_geom = body if keep_out_geom is None else keep_out_geom.union(body)
                parts["stack"] = body
        # Beside the walls of a flat region the stack's distance field is contoured between
        # the grid nodes (`planning.clearance.body_keep_out`), not kept out by whole cells;
        # on a curved one (the dome, the freeform part) the cells with their corners stay:
        # there the contour let the sander touch the block (sphere_cap seed 6, session 6).
        near_walls = [q for q in (wall_edge, extra) if q is not None and len(q)]
        lift1 = _pad_axis_lift(frame, pts, model, tool_radius, iterations=1)
        if near_walls and _is_flat(pieces, lift1, frame, tool_radius):
            body = body_keep_out(
                shapely.union_all([p.area_shape for p in pieces]).bounds,
                frame.to_plane,
                lift1,
                np.vstack(near_walls),
                cyl,
                wall_clearance_m,
                tool_radius / WALL_BODY_CELLS_PER_RADIUS,
            )
            if not body.is_empty:
                keep_out_geom = body if keep_out_geom is None else keep_out_geom.union(body)
                parts["stack"] = _union(parts.get("stack"), body)
                stack_clearance = min(stack_clearance, wall_clearance_m)
        elif near_walls:
            for points, cells in (
                (wall_edge, WALL_BODY_CELLS_PER_RADIUS),
                (extra, WALL_BODY_CELLS_PER_RADIUS),
            ):
                if points is None or not len(points):
                    continue
                cell_body = _body_keep_out(
                    pieces, frame, pts, model, points, cyl, tool_radius, wall_clearance_m, cells
                )
                if cell_body is not None:
                    keep_out_geom = (
                        cell_body if keep_out_geom is None else keep_out_geom.union(cell_body)
                    )
                    parts["stack"] = _union(parts.get("stack"), cell_body)
                    stack_clearance = min(stack_clearance, wall_clearance_m)

    plans: list[_PiecePlan] = []
    dropped: list[DroppedRegion] = []
    too_small: list[RegionTooSmallError] = []
    surface_lift = SurfaceProjector(frame, pts, model).lift  # the rim inset on the surface
    rooms: list[SurfaceInset | None] = []
    planned: list[bool] = []
    for piece in pieces:
        rooms.append(None)
        planned.append(False)
        shape = piece.area_shape
        c = shape.centroid
        centroid = frame.to_world(np.array([[c.x, c.y, 0.0]]))[0]
        where = (float(centroid[0]), float(centroid[1]), float(centroid[2]))
        if shape.area < min_area:
            dropped.append(
                DroppedRegion(
                    float(shape.area),
                    where,
                    f"smaller than {min_area * 1e4:.3g} cm² "
                    f"({MIN_PIECE_FOOTPRINT_FRACTION:g} of the pad's footprint)",
                )
            )
            continue
        try:
            room = surface_inset(piece.outer, surface_lift, frame.normal, tool_radius)
            rooms[-1] = room
            plans.append(
                _plan_piece(piece, frame, tool_radius, spacing, keep_out_geom, overrun, room)
            )
            planned[-1] = True
        except RegionTooSmallError as err:
            too_small.append(err)
            dropped.append(
                DroppedRegion(
                    float(shape.area),
                    where,
                    f"too narrow for the pad: {err.width_m * 100:.3g} cm wide, the tool "
                    f"centre needs {err.needed_width_m * 100:.3g} cm",
                )
            )
    if not plans:
        if too_small:
            raise max(too_small, key=lambda e: e.area_m2)
        largest = max(d.area_m2 for d in dropped)
        raise RegionTooSmallError(
            f"region too small for one pass: its largest piece has {largest * 1e4:.3g} cm², "
            f"below the smallest piece planned ({min_area * 1e4:.3g} cm²)",
            width_m=float("nan"),
            needed_width_m=2.0 * (tool_radius - overrun),
            tool_radius_m=tool_radius,
            area_m2=largest,
        )
    plans = _order_pieces(plans)
    return _assemble(
        plans,
        frame=frame,
        pts=pts,
        model=model,
        spacing_pose=spacing_pose,
        approach_height_m=approach_height_m,
        feed_m_s=feed_m_s,
        spacing=spacing,
        tool_radius=tool_radius,
        dropped=tuple(dropped),
        notes=notes,
        room=PadRoom(
            frame=frame,
            pieces=tuple(pieces),
            surface_rooms=tuple(rooms),
            planned=tuple(planned),
            lift=surface_lift,
            tool_radius_m=tool_radius,
            overrun_m=overrun,
            keep_out=parts.get("keep_out"),
            wall=parts.get("wall"),
            stack=parts.get("stack"),
            keep_out_margin_m=keep_out_margin_m,
            wall_clearance_m=wall_clearance_m,
            stack_clearance_m=stack_clearance,
        ),
    )


def _union(a: BaseGeometry | None, b: BaseGeometry) -> BaseGeometry:
    return b if a is None else a.union(b)


#: A region is flat for the tool-stack check when the pad's axis, at points 5 mm apart over
#: it, tilts at most this far (degrees) from the region's normal at 95 % of them (the slope's
#: Poisson surface: 1.1-2.1; the freeform part and the dome: over 20).
FLAT_TILT_DEG = 5.0


def _is_flat(
    pieces: list[Region2D],
    lift: Callable[[NDArray], tuple[NDArray, NDArray]],
    frame: PlaneFrame,
    tool_radius: float,
) -> bool:
    """Whether the pad's axis over the region stays within FLAT_TILT_DEG of its normal."""
    shape = shapely.union_all([p.area_shape for p in pieces])
    x0, y0, x1, y1 = shape.bounds
    step = max(0.005, tool_radius / 5.0)
    g = np.mgrid[x0:x1:step, y0:y1:step].reshape(2, -1).T
    g = g[shapely.contains(shape, shapely.points(g))]
    if len(g) == 0:
        return False
    _, n = lift(g)
    tilt = np.degrees(np.arccos(np.clip(np.abs(n @ frame.normal), -1.0, 1.0)))
    return bool(np.quantile(tilt, 0.95) <= FLAT_TILT_DEG)


def _cylinders(tool_body: Sequence[tuple[float, float, float]]) -> list[tuple[float, float, float]]:
    """The tool stack's (radius, start, end) cylinders as floats, checked."""
    cyl = [(float(r), float(a), float(b)) for r, a, b in tool_body]
    for r, a, b in cyl:
        if not (np.isfinite([r, a, b]).all() and r > 0 and 0 <= a < b):
            raise PlanningError(
                f"tool_body cylinders must be (radius > 0, start >= 0, end > start) metres; "
                f"got {(r, a, b)}"
            )
    return cyl


def _body_keep_out(
    pieces: list[Region2D],
    frame: PlaneFrame,
    pts: NDArray,
    model: Any,
    keep_out_pts: NDArray,
    tool_body: Sequence[tuple[float, float, float]],
    tool_radius: float,
    margin: float,
    cells_per_radius: float = BODY_CELLS_PER_RADIUS,
) -> BaseGeometry | None:
    """Plane cells (pitch tool_radius / `cells_per_radius`) where the tilted tool stack
    would touch a keep-out point (`planning.clearance.body_blocked`), as one geometry; only
    cells within the stack's reach of a keep-out point are checked. A grid finer than
    `BODY_CELLS_PER_RADIUS` checks only its cells within a coarse cell of where the coarse
    grid, with the fine grid's slack added to the margin, is blocked (elsewhere the stack is
    that much further from every point, so the fine cells there are free)."""
    cyl = _cylinders(tool_body)
    shape = shapely.union_all([p.area_shape for p in pieces])
    if shape.is_empty:
        return None
    x0, y0, x1, y1 = shape.bounds
    reach = max(b + r for r, _, b in cyl) * (1.0 + np.sin(STACK_MAX_TILT_RAD)) + margin
    ko_tree = cKDTree(frame.to_plane(keep_out_pts)[:, :2])
    lift = _pad_axis_lift(frame, pts, model, tool_radius, iterations=1)
    # the executed axis lags where the surface turns: the stack clears a cone of axes there
    tilt_at = lag_tilt(lift, (x0, y0, x1, y1))

    def grid(cell: float) -> tuple[int, int, NDArray]:
        nx = int(np.ceil((x1 - x0) / cell)) + 1
        ny = int(np.ceil((y1 - y0) / cell)) + 1
        check_grid((nx, ny), cell, "the tool-body clearance check")
        gi, gj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        return nx, ny, np.column_stack([x0 + gi.ravel() * cell, y0 + gj.ravel() * cell])

    def blocked_at(centres: NDArray, cell: float, extra: float) -> NDArray:
        # A pad centre anywhere in a free cell is within half a cell diagonal of its centre.
        near, _ = ko_tree.query(centres, distance_upper_bound=reach + extra)
        check = np.flatnonzero(np.isfinite(near))
        out = np.zeros(len(centres), dtype=bool)
        if len(check):
            sub = centres[check]
            tilt = tilt_at(sub)  # the corners are within half a cell: the same tilt
            hit = body_blocked(
                sub, lift, keep_out_pts, cyl, margin + extra + cell / np.sqrt(2.0), tilt
            )
            # On a curved surface the stack also tilts across the cell (on the 6 cm dome at
            # 30 deg its top, 12 cm up, swings ~5 mm over a half diagonal): check the corners.
            for dx, dy in ((-0.5, -0.5), (-0.5, 0.5), (0.5, -0.5), (0.5, 0.5)):
                rest = ~hit
                if rest.any():
                    corner = sub[rest] + cell * np.array([dx, dy])
                    hit[rest] = body_blocked(
                        corner,
                        lift,
                        keep_out_pts,
                        cyl,
                        margin + extra + cell / 2.0,
                        tilt[rest],
                    )
            out[check] = hit
        return out

    cell = tool_radius / cells_per_radius
    nx, ny, centres = grid(cell)
    if cells_per_radius > BODY_CELLS_PER_RADIUS:
        coarse = tool_radius / BODY_CELLS_PER_RADIUS
        _, _, c_centres = grid(coarse)
        c_blocked = blocked_at(c_centres, coarse, cell / np.sqrt(2.0))
        if not c_blocked.any():
            return None
        d, _ = cKDTree(c_centres[c_blocked]).query(centres, distance_upper_bound=coarse * 1.5)
        near_blocked = np.isfinite(d)
        # Fine cells farther than FINE_BAND_COARSE_CELLS coarse cells from every free coarse
        # cell lie deep in the blocked area: kept out unchecked (the safe side), so only the
        # band along the free room's edge is checked finely (the dome: a third of the cells).
        near_free = np.ones(len(centres), dtype=bool)
        if not c_blocked.all():
            d_free, _ = cKDTree(c_centres[~c_blocked]).query(
                centres, distance_upper_bound=coarse * FINE_BAND_COARSE_CELLS
            )
            near_free = np.isfinite(d_free)
        blocked = near_blocked & ~near_free
        screen = np.flatnonzero(near_blocked & near_free)
        blocked[screen] = blocked_at(centres[screen], cell, 0.0)
    else:
        blocked = blocked_at(centres, cell, 0.0)
    if not blocked.any():
        return None
    return _mask_polygon(blocked.reshape(nx, ny), np.array([x0, y0]), cell)


#: Most poses a path may have: a raster of the box top has about 2000.
MAX_POSES = 500_000


def _check_size(pieces: list[Region2D], spacing: float, spacing_pose: float) -> None:
    """Refuse a region whose raster would need more than MAX_POSES poses (the estimate is
    area / spacing / pose spacing), naming its extent: a cloud in millimetres read as metres
    gives a million times the area, and every later step would grow with it."""
    area = sum(float(p.area_shape.area) for p in pieces)
    poses = area / spacing / spacing_pose
    if poses > MAX_POSES:
        x0, y0, x1, y1 = shapely.union_all([p.outer for p in pieces]).bounds
        raise PlanningError(
            f"the region spans {x1 - x0:.4g} x {y1 - y0:.4g} m ({area:.4g} m²): at a pass "
            f"spacing of {spacing:.3g} m its raster would need about {poses:.3g} poses (at most "
            f"{MAX_POSES:.3g}); is the cloud in metres (a table-top workpiece spans a few "
            f"metres at most)?"
        )


def _fill_small_holes(pieces: list[Region2D], min_area: float) -> tuple[list[Region2D], int]:
    """The pieces without their inner holes smaller than `min_area`, and how many were filled.

    A hole inside the region that is smaller than the pad's footprint is passed over (the pad
    spans it): most are gaps in the data (a sensor dropout, a hole of a sparse reconstruction),
    and keeping the pad's centre a radius away from each would cut every pass that comes near.
    Holes that touch the outline (notches) keep their role."""
    out, filled = [], 0
    for p in pieces:
        rim = p.outer.exterior if isinstance(p.outer, Polygon) else p.outer.boundary
        keep = tuple(h for h in p.holes if h.area >= min_area or h.distance(rim) <= 1e-9)
        filled += len(p.holes) - len(keep)
        out.append(Region2D(outer=p.outer, holes=keep))
    return out, filled


@dataclass(frozen=True, eq=False)
class _PiecePlan:
    """The passes of one piece in visiting order, plane frame and rectangle frame."""

    rows: RowPlan
    a: NDArray
    w: NDArray
    direction: NDArray
    segments_uv: list[tuple[NDArray, NDArray]]
    seg_pass: list[int]
    seg_rect: list[tuple[tuple[float, float], tuple[float, float]]]


def _plan_piece(
    piece: Region2D,
    frame: PlaneFrame,
    tool_radius: float,
    spacing: float,
    keep_out: BaseGeometry | None,
    overrun: float,
    surface_room: SurfaceInset | None = None,
) -> _PiecePlan:
    """Raster of one piece along the long side of its minimum-area rectangle (the rim inset
    on the surface with ``surface_room``, `planning.room.surface_inset`)."""
    outline = piece.area_shape
    hull_pts = np.concatenate(
        [np.asarray(g.exterior.coords) for g in getattr(outline, "geoms", [outline])]
    )
    rect: Rectangle = min_area_rectangle(hull_pts, prefer=prefer_direction(frame, outline))
    a = rect.axes[0]
    direction = canonical_sign(frame.vectors_to_world(np.array([a[0], a[1], 0.0])))
    a = np.array([direction @ frame.u, direction @ frame.v])
    a /= np.linalg.norm(a)
    w = np.array([-a[1], a[0]])  # in-plane, so (a, w, normal) is right-handed
    rows = plan_rows(piece, a, w, tool_radius, spacing, keep_out, overrun, surface_room)
    segments_uv, seg_pass, seg_rect = order_segments(
        rows.rows,
        a,
        w,
        rows.regular,
        rows.contours,
        rows.end_links,
        max_link=LINK_MAX_SPACINGS * spacing,
        detours=rows.detours,
        corners=rows.corners,
    )
    return _PiecePlan(rows, a, w, direction, segments_uv, seg_pass, seg_rect)


def _order_pieces(plans: list[_PiecePlan]) -> list[_PiecePlan]:
    """Largest piece first (it sets the path's direction), then always the piece whose first
    pass starts nearest to where the previous piece ended."""
    remaining = list(plans)
    out = [remaining.pop(0)]
    while remaining:
        here = out[-1].segments_uv[-1][1]
        k = min(
            range(len(remaining)),
            key=lambda i: float(np.linalg.norm(remaining[i].segments_uv[0][0] - here)),
        )
        out.append(remaining.pop(k))
    return out


def _assemble(
    plans: list[_PiecePlan],
    *,
    frame: PlaneFrame,
    pts: NDArray,
    model: Any,
    spacing_pose: float,
    approach_height_m: float,
    feed_m_s: float,
    spacing: float,
    tool_radius: float,
    dropped: tuple[DroppedRegion, ...],
    notes: tuple[str, ...],
    room: PadRoom | None = None,
) -> ToolPath:
    """Poses of the ordered pieces: approach, passes and links, lifts between pieces, retract."""
    lift = _pad_axis_lift(frame, pts, model, tool_radius)
    projector = _PadAxisProjector(lift)
    segments_uv = [s for p in plans for s in p.segments_uv]
    sampled = resample_segments(projector, segments_uv, spacing_pose)
    piece_of = [k for k, p in enumerate(plans) for _ in p.segments_uv]
    offsets = np.cumsum([0] + [max(p.seg_pass) + 1 for p in plans])
    # rank -1: a move in contact between two pass ends (passes.end_links), no pass
    seg_pass = [
        int(offsets[k]) + r if r >= 0 else -1 for k, p in enumerate(plans) for r in p.seg_pass
    ]
    seg_rect = [s for p in plans for s in p.seg_rect]

    pos: list[NDArray] = []
    nor: list[NDArray] = []
    pidx: list[NDArray] = []
    contact: list[NDArray] = []
    move: list[NDArray] = []
    block: list[NDArray] = []

    def add(p: NDArray, n: NDArray, pi: int, c: bool, m: int) -> None:
        block.append(np.full(len(p), len(block)))
        pos.append(p)
        nor.append(n)
        pidx.append(np.full(len(p), pi))
        contact.append(np.full(len(p), c))
        move.append(np.full(len(p), m))

    n_lifts = 0
    first_p, first_n = sampled[0][1][:1], sampled[0][2][:1]
    add(first_p + approach_height_m * first_n, first_n, -1, False, APPROACH)
    for i, (_, xyz, normals) in enumerate(sampled):
        if i > 0:
            u0, u1 = segments_uv[i - 1][1], segments_uv[i][0]
            n_link = int(np.ceil(np.linalg.norm(u1 - u0) / spacing_pose))
            t = np.linspace(0.0, 1.0, n_link + 1)
            same_piece = piece_of[i] == piece_of[i - 1]
            stay = False
            (_, prev_end), (next_start, _) = seg_rect[i - 1], seg_rect[i]
            short = (
                float(np.hypot(*np.subtract(prev_end, next_start))) <= LINK_MAX_SPACINGS * spacing
            )
            if same_piece and prev_end == next_start:
                stay = True  # the next segment of a contour pass
            elif same_piece and short:
                stay = bool(
                    plans[piece_of[i]].rows.link_room.covers(LineString([prev_end, next_start]))
                )
            if stay:
                if n_link > 1:
                    p, n = lift(u0 + t[1:-1, None] * (u1 - u0))
                    add(p, n, -1, True, TRANSITION)
            else:
                n_lifts += 1
                p, n = lift(u0 + t[:, None] * (u1 - u0))
                add(p + approach_height_m * n, n, -1, False, LIFT)
        # a contour pass's next segment starts where the last ended: no pose twice
        skip = int(
            i > 0 and seg_rect[i - 1][1] == seg_rect[i][0] and piece_of[i] == piece_of[i - 1]
        )
        add(xyz[skip:], normals[skip:], seg_pass[i], True, PASS if seg_pass[i] >= 0 else TRANSITION)
    last_p, last_n = sampled[-1][1][-1:], sampled[-1][2][-1:]
    add(last_p + approach_height_m * last_n, last_n, -1, False, RETRACT)

    positions = np.concatenate(pos)
    normals_all = np.concatenate(nor)
    in_contact = np.concatenate(contact)
    direction = plans[0].direction
    tangents = pose_tangents(positions, normals_all, in_contact, np.concatenate(block), direction)
    both = in_contact[:-1] & in_contact[1:]
    contact_length = float(np.linalg.norm(np.diff(positions, axis=0), axis=1)[both].sum())
    metrics = _metrics(plans, spacing, tool_radius, contact_length, n_lifts)
    return ToolPath(
        positions=positions,
        normals=normals_all,
        tangents=tangents,
        pass_index=np.concatenate(pidx),
        in_contact=in_contact,
        move=np.concatenate(move),
        direction=direction,
        feed_m_s=feed_m_s,
        spacing_m=spacing,
        tool_radius_m=tool_radius,
        metrics=metrics,
        dropped_pieces=dropped,
        notes=notes,
        room=room,
    )


def _metrics(
    plans: list[_PiecePlan],
    spacing: float,
    tool_radius: float,
    contact_length: float,
    n_lifts: int,
) -> PathMetrics:
    gaps_min, gaps_max, repeated, twice_area, area = [], [], 0, 0.0, 0.0
    n_passes = ideal = n_fill = 0
    for p in plans:
        # the raster lines' segments (contour passes are not along the raster axis)
        lines = [s for s in p.seg_rect if s[0][1] == s[1][1] and s[0][1] in p.rows.rows]
        g0, g1, rep, mult = line_metrics(lines, p.rows.regular, p.rows.target, tool_radius)
        if np.isfinite(g0):
            gaps_min.append(g0)
            gaps_max.append(g1)
        repeated += rep
        piece_area = float(p.rows.target.area)
        twice_area += mult * piece_area
        area += piece_area
        n_passes += len(p.rows.rows) + len(p.rows.contours)
        n_fill += len(p.rows.rows) - len(p.rows.regular) + len(p.rows.contours)
        ideal += p.rows.ideal_passes
    return PathMetrics(
        n_pieces=len(plans),
        n_passes=n_passes,
        ideal_passes=ideal,
        n_fill_passes=n_fill,
        spacing_m=spacing,
        gap_min_m=min(gaps_min) if gaps_min else float("nan"),
        gap_max_m=max(gaps_max) if gaps_max else float("nan"),
        repeated_lines=repeated,
        multiple_coverage_fraction=twice_area / area if area else 0.0,
        target_area_m2=area,
        contact_length_m=contact_length,
        ideal_contact_length_m=area / spacing,
        n_lifts=n_lifts,
    )


def _pad_tilt(
    frame: PlaneFrame,
    pts: NDArray,
    model: Any,
    tool_radius: float,
    tool_body: Sequence[tuple[float, float, float]] | None,
    bounds: tuple[float, float, float, float],
) -> PadTilt | None:
    """The pad's tilt for the wall keep-out (`planning.walls.PadTilt`): its axis from the
    stack's lift and the axis lag, its thickness where the stack begins; None without a
    tool body (the pad's thickness unknown: the untilted disc is kept out)."""
    if not tool_body:
        return None
    lift = _pad_axis_lift(frame, pts, model, tool_radius, iterations=1)

    def axis(uv: NDArray) -> NDArray:
        n = lift(uv)[1]
        return np.column_stack([n @ frame.u, n @ frame.v, n @ frame.normal])

    thickness = min(float(start) for _, start, _ in _cylinders(tool_body))
    return PadTilt(tool_radius, thickness, axis, lag_tilt(lift, bounds))


def _pad_axis_lift(
    frame: PlaneFrame, pts: NDArray, model: Any, tool_radius: float, *, iterations: int = 3
) -> Callable[[NDArray], tuple[NDArray, NDArray]]:
    """(Q, 2) plane points -> surface points and the pad's axis there: the normal of the plane
    the flat pad rests on, fitted over its footprint, not the model's point normal.

    On a reconstructed mesh (a model with ``vertices``) the plane is fitted to the mesh
    vertices within the pad radius (`SurfaceProjector.footprint_normals`: every vertex under the
    pad counts, which averages the waves of a noisy scan's mesh best); on an analytic model or
    the points' local fit, to a disc of footprint points put on it by its own projection
    (`planning.pad_normals.footprint_normals`: exact on a plane, radial on a sphere).
    """
    if model is not None and getattr(model, "vertices", None) is not None:
        mesh_projector = SurfaceProjector(frame, pts, model, normal_radius_m=tool_radius)
        return mesh_projector.lift
    projector = SurfaceProjector(frame, pts, model)

    def to_surface(q: NDArray) -> NDArray:
        if model is not None:
            return project_with_model(model, q)[0]
        return projector.lift(frame.to_plane(q)[:, :2])[0]

    def lift(uv: NDArray) -> tuple[NDArray, NDArray]:
        p, n = projector.lift(uv)
        return p, footprint_normals(p, n, tool_radius, to_surface, iterations=iterations)

    return lift


class _PadAxisProjector:
    """A `SurfaceProjector`-like object whose ``lift`` gives the pad's axis (for resampling)."""

    def __init__(self, lift: Callable[[NDArray], tuple[NDArray, NDArray]]) -> None:
        self.lift = lift
