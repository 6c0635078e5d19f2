"""Raster passes of a region: rows across the raster direction, cut to the room, and filled."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry.base import BaseGeometry

from planning.errors import RegionTooSmallError
from planning.fill import Chain, contour_passes, fill_rows, trace_footprints
from planning.region import Region2D, allowed_region, forbidden_region
from planning.room import Room, Segment, SurfaceInset, to_rect

__all__ = ["RowPlan", "even_rows", "order_segments", "plan_rows"]


#: The closing radius of the outline smoothing, in edge overruns v.
SMOOTH_OVERRUNS = 2.0


@dataclass(frozen=True, eq=False)
class RowPlan:
    """The passes of one piece of region, in the rectangle frame (x along the raster axis)."""

    rows: dict[float, list[Segment]]
    """y -> segments (x_start, x_end) along the row, sorted."""
    regular: tuple[float, ...]
    """The y of the evenly spaced raster lines (the others in `rows` are fill passes)."""
    link_room: BaseGeometry
    """Where a move between passes may stay on the surface."""
    target: BaseGeometry
    """The region itself (outer minus holes), rectangle frame."""
    width_m: float
    """Extent of the region across the raster direction."""
    ideal_passes: int
    """Passes of the even raster over `width_m` (no holes, no keep-out, no fill)."""
    contours: tuple[Chain, ...] = ()
    """Contour passes (`planning.fill.contour_passes`): vertices (x, y) of each, rectangle frame."""


def _too_small(target: BaseGeometry, inset: float, tool_radius: float, cut: bool) -> None:
    """Raise RegionTooSmallError with the region's widest room (its largest inscribed circle)."""
    polys = [g for g in getattr(target, "geoms", [target]) if not g.is_empty]
    width = 0.0
    for g in polys:
        tol = max(1e-5, 1e-3 * float(np.sqrt(g.area)))
        circle = shapely.maximum_inscribed_circle(g, tolerance=tol)
        width = max(width, 2.0 * float(circle.length))
    why = "and it keeps tool_radius from holes and keep-out points, " if cut else ""
    raise RegionTooSmallError(
        f"region too small for one pass: it is {width:.4g} m wide at its widest (the diameter "
        f"of the largest circle inside it), and the tool centre must keep e = tool_radius - "
        f"edge_overrun_m = {inset:.4g} m from the outline {why}so the region needs to be at "
        f"least 2 e = {2 * inset:.4g} m wide (use a smaller tool_radius or allow a larger "
        f"edge_overrun_m)",
        width_m=width,
        needed_width_m=2.0 * inset,
        tool_radius_m=tool_radius,
        area_m2=float(target.area),
        has_obstacles=cut,
    )


def even_rows(y_lo: float, y_hi: float, edge: float, spacing: float) -> list[float]:
    """Raster lines across [y_lo, y_hi]: the first and last `edge` inside, the fewest lines
    whose equal gaps are at most `spacing`; one line down the middle when the extent is at
    most 2 `edge`."""
    span = (y_hi - y_lo) - 2.0 * edge
    if span <= 0.0:
        return [0.5 * (y_lo + y_hi)]
    n = int(np.ceil(span / spacing - 1e-9)) + 1
    return [float(y) for y in np.linspace(y_lo + edge, y_hi - edge, n)]


def plan_rows(
    region: Region2D,
    rect_a: NDArray,
    rect_w: NDArray,
    tool_radius: float,
    spacing: float,
    keep_out: BaseGeometry | None,
    overrun: float,
    surface_room: SurfaceInset | None = None,
) -> RowPlan:
    """Passes (y -> segments along x, rectangle frame) over `region` and the room for moves.

    The rectangle frame has x along the raster axis `rect_a` and y along `rect_w`; spacing,
    edge and fill policies are in `planning.raster`. Raises RegionTooSmallError when the tool
    centre has no room. With ``surface_room`` (`planning.room.surface_inset`, a region whose
    surface tilts at its rim) the insets from the outline are measured on the surface, and
    the outer raster lines go as far out as the room is whole along them (no in-plane edge).
    """
    inset = tool_radius - overrun
    outer = to_rect(region.outer, rect_a, rect_w)
    holes = tuple(to_rect(h, rect_a, rect_w) for h in region.holes)
    # The target (what coverage and fill passes measure) is the region as given; the room
    # for the tool centre comes from the smoothed outline.
    target = Region2D(outer=outer, holes=holes).area_shape
    if overrun > 0.0:
        # Smooth the outline (crop and reconstruction noise along a straight rim): a closing
        # by 2 v fills dents narrower than 4 v, which would cut passes short, and an opening
        # by v removes spikes narrower than 2 v, which would shift every raster line.
        d = SMOOTH_OVERRUNS * overrun
        smooth = outer.buffer(d, quad_segs=16).buffer(-d - overrun, quad_segs=16)
        smooth = smooth.buffer(overrun, quad_segs=16)
        outer = smooth if smooth.area > 0.5 * outer.area else outer
    region_r = Region2D(outer=outer, holes=holes)
    keep_out_r = None if keep_out is None else to_rect(keep_out, rect_a, rect_w)

    def room_at(inset_m: float) -> BaseGeometry:
        if surface_room is None:
            return allowed_region(
                region_r, inset_m=inset_m, hole_clearance_m=tool_radius, keep_out=keep_out_r
            )
        inner = to_rect(surface_room(inset_m), rect_a, rect_w)
        forbidden = forbidden_region(region_r, hole_clearance_m=tool_radius, keep_out=keep_out_r)
        return inner if forbidden is None else inner.difference(forbidden)

    allowed = room_at(inset)
    soft = room_at(max(0.0, tool_radius - 1.5 * overrun))
    room = Room(strict=allowed, soft=soft, end_slack=0.5 * overrun)
    # Raster lines span the smoothed outline (a spike of the rim does not shift them).
    x_lo, y_lo, x_hi, y_hi = region_r.area_shape.bounds
    width = y_hi - y_lo
    cut = bool(holes) or keep_out_r is not None
    if allowed.is_empty or (allowed.area <= 0.0 and allowed.length <= 0.0):
        _too_small(target, inset, tool_radius, cut)
    # Edge passes lie e_edge = tool_radius - v / 2 inside the near and far edges: their
    # footprint overruns the edge by v / 2, and a pass that far in still meets the room left
    # for the tool centre along its whole length when the outline wiggles by less than that.
    edge = tool_radius - 0.5 * overrun if surface_room is None else 0.0
    # ... and no further in from the rim than the strict room is whole along them (Room.span).
    first, last = y_lo + edge, y_hi - edge
    if last > first:
        s_lo, s_hi = room.span(y_lo, y_hi, x_lo - 1.0, x_hi + 1.0)
        first, last = max(first, s_lo), min(last, s_hi)
    ys = (
        even_rows(first - edge, last + edge, edge, spacing)
        if last > first
        else [0.5 * (y_lo + y_hi)]
    )
    rows: dict[float, list[Segment]] = {}
    for y in ys:
        segs = room.segments(float(y), x_lo - 1.0, x_hi + 1.0)
        if segs:
            rows[float(y)] = segs
    regular = tuple(rows)
    # Edge passes along the room's boundary where the lines leave a strip at the rim, then
    # row fills over what is still uncovered.
    contours = contour_passes(rows, target, room, tool_radius)
    fill_target = target.difference(trace_footprints(contours, tool_radius)) if contours else target
    fill_rows(rows, fill_target, room, tool_radius)
    if not rows:
        _too_small(target, inset, tool_radius, cut)
    # Where a move between passes may stay in contact: footprint out of holes and keep-out
    # points, overrun of the outline at most 2 v (a short move; lifting is the alternative).
    link_room = room_at(max(0.0, tool_radius - 2.0 * overrun))
    return RowPlan(
        rows=rows,
        regular=regular,
        link_room=link_room.buffer(1e-7),
        target=target,
        width_m=float(width),
        ideal_passes=len(ys),
        contours=tuple(contours),
    )


def order_segments(
    rows: dict[float, list[Segment]],
    a: NDArray,
    w: NDArray,
    regular: tuple[float, ...] | None = None,
    contours: tuple[Chain, ...] = (),
) -> tuple[
    list[tuple[NDArray, NDArray]], list[int], list[tuple[tuple[float, float], tuple[float, float]]]
]:
    """Visiting order of the pass segments: (plane (start, end) per segment, pass rank per
    segment, rectangle-frame ((x, y) start, (x, y) end) per segment).

    The regular raster lines (`regular`; all rows when None) are visited boustrophedon: in
    order across the raster direction, the first along +direction, each next one entered at
    its end nearer to where the previous one ended (full-length passes alternate direction;
    the segments of a line cut by a hole or keep-out follow each other along the line). Each
    fill segment is then inserted where it adds the least travel (cheapest insertion, either
    way round), so a short fill pass next to a keep-out is done on the way past it instead of
    costing a move across the region. Each contour pass (`contours`, vertices in the
    rectangle frame) is then inserted whole the same way, as consecutive segments. The pass
    rank numbers the lines (and contour passes) in visiting order.
    """
    reg = sorted(rows) if regular is None else sorted(y for y in regular if y in rows)
    order: list[tuple[float, float, float]] = []  # (x_start, x_end, y)
    here: float | None = None
    for y in reg:
        forward = rows[y]
        backward = [(x1, x0) for x0, x1 in reversed(rows[y])]
        if here is None:
            segs = forward
        else:
            segs = forward if abs(forward[0][0] - here) <= abs(backward[0][0] - here) else backward
        here = segs[-1][1]
        order.extend((xs, xe, y) for xs, xe in segs)
    fills = sorted((x0, x1, y) for y in rows if y not in set(reg) for x0, x1 in rows[y])
    if not order and fills:
        order.append(fills.pop(0))

    def dist(p: tuple[float, float], q: tuple[float, float]) -> float:
        return float(np.hypot(p[0] - q[0], p[1] - q[1]))

    for x0, x1, y in fills:
        best: tuple[float, int, tuple[float, float, float]] | None = None
        for pos in range(len(order) + 1):
            prev = (order[pos - 1][1], order[pos - 1][2]) if pos > 0 else None
            nxt = (order[pos][0], order[pos][2]) if pos < len(order) else None
            for seg in ((x0, x1, y), (x1, x0, y)):
                s0, s1 = (seg[0], y), (seg[1], y)
                cost = (dist(prev, s0) if prev else 0.0) + (dist(s1, nxt) if nxt else 0.0)
                cost -= dist(prev, nxt) if prev and nxt else 0.0
                if best is None or cost < best[0] - 1e-12:
                    best = (cost, pos, seg)
        assert best is not None
        order.insert(best[1], best[2])
    # As point pairs with a line key (a row's y, or ("contour", i)), so chains can go in.
    Pt = tuple[float, float]
    steps: list[tuple[Pt, Pt, object]] = [((xs, y), (xe, y), y) for xs, xe, y in order]
    for i, chain in enumerate(contours):
        pts = [(float(x), float(y)) for x, y in chain]
        best_c: tuple[float, int, list[Pt]] | None = None
        for pos in range(len(steps) + 1):
            prev = steps[pos - 1][1] if pos > 0 else None
            nxt = steps[pos][0] if pos < len(steps) else None
            for way in (pts, pts[::-1]):
                cost = (dist(prev, way[0]) if prev else 0.0) + (dist(way[-1], nxt) if nxt else 0.0)
                cost -= dist(prev, nxt) if prev and nxt else 0.0
                if best_c is None or cost < best_c[0] - 1e-12:
                    best_c = (cost, pos, way)
        assert best_c is not None
        _, pos, way = best_c
        steps[pos:pos] = [(p, q, ("contour", i)) for p, q in pairwise(way)]
    segments_uv: list[tuple[NDArray, NDArray]] = []
    seg_pass: list[int] = []
    seg_rect: list[tuple[tuple[float, float], tuple[float, float]]] = []
    rank: dict[object, int] = {}
    for (xs, ys), (xe, ye), key in steps:
        rank.setdefault(key, len(rank))
        seg_rect.append(((xs, ys), (xe, ye)))
        segments_uv.append((xs * a + ys * w, xe * a + ye * w))
        seg_pass.append(rank[key])
    return segments_uv, seg_pass, seg_rect
