"""Raster passes of a region: rows across the raster direction, cut to the room, and filled."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import substring

from planning.errors import RegionTooSmallError
from planning.fill import (
    CONTOUR_SIMPLIFY_RADII,
    Chain,
    contour_passes,
    fill_rows,
    footprints,
    trace_footprints,
)
from planning.region import Region2D, allowed_region, forbidden_region
from planning.room import Room, Segment, SurfaceInset, row_segments, to_rect

__all__ = [
    "BOUNDARY_SIMPLIFY_M",
    "END_LINK_DETOUR",
    "END_LINK_MIN_FOOTPRINT_FRACTION",
    "GAP_LINK_MAX_DETOUR_M",
    "RowPlan",
    "along_boundary",
    "corner_moves",
    "end_links",
    "end_reach",
    "even_rows",
    "extend_row_ends",
    "gap_links",
    "order_segments",
    "plan_rows",
    "turn_links",
]


#: The closing radius of the outline smoothing, in edge overruns v.
SMOOTH_OVERRUNS = 2.0
#: A move in contact between two neighbouring pass ends (`end_links`) is planned where it
#: sands at least this fraction of a footprint that the passes leave uncovered.
END_LINK_MIN_FOOTPRINT_FRACTION = 0.005
#: ... and where, along the room's boundary, it is at most this many times the straight line.
END_LINK_DETOUR = 1.15
#: Where a keep-out area or hole cuts a regular line, the move between its two pieces follows
#: the room's boundary in contact when that way is at most this much longer than the straight
#: gap (metres), instead of lifting off (up and down the approach height, 2 x 5 cm by
#: default, and a landing): on the chair's seat the last line met a corner of the tool
#: stack's keep-out beside the seat's rising rim on 2 of 20 seeds, and the lift made the
#: path 0.10 m (12 %) longer than on the others (`gap_links`).
GAP_LINK_MAX_DETOUR_M = 0.05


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
    end_links: tuple[Chain, ...] = ()
    """Moves in contact between neighbouring pass ends (`end_links`), rectangle frame."""
    detours: tuple[Chain, ...] = ()
    """Moves in contact along the room's boundary that replace a lift between two ends the
    tour visits one after the other: round a cut of a regular line (`gap_links`), or a turn
    whose straight move would leave the room (`turn_links`); rectangle frame."""
    corners: tuple[Chain, ...] = ()
    """Moves in contact from an outer line's end out across the lines to the strict room's
    edge (`corner_moves`): (pass end, corner point), rectangle frame."""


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


def end_reach(tool_radius: float, gap: float) -> float:
    """How far from a straight outline across the passes a pass may end so that the footprints
    of two neighbouring pass ends `gap` apart still meet at the outline: sqrt(r² - (gap/2)²)
    (0 when the gap is 2 r or wider: the discs meet nowhere).

    Where the boustrophedon turns, the move along the outline between two pass ends sands the
    strip between them; at the other end of the pair nothing does, and with the ends e = r - v
    from the outline the footprints leave a scallop at the outline between them whenever
    e² + (gap/2)² > r² (the box top: r 62.5 mm, e 50 mm, gap 86 mm, 5 mm deep)."""
    half = 0.5 * float(gap)
    return float(np.sqrt(tool_radius**2 - half**2)) if half < tool_radius else 0.0


def extend_row_ends(
    rows: dict[float, list[Segment]],
    regular: tuple[float, ...],
    room: Room,
    tool_radius: float,
    inset: float,
    x_lo: float,
    x_hi: float,
) -> None:
    """Lengthen the regular lines' segments, in place, toward the outline by up to
    inset - `end_reach` (the gap: the wider one to a neighbouring line), never beyond the soft
    room (`Room.soft`, which keeps max(0, r - 1.5 v) from the outline and the full clearance
    from holes, keep-out points and walls: an end cut by one of those does not move). So the
    scallop between two neighbouring pass ends that no turn joins is sanded too."""
    ys = sorted(y for y in regular if y in rows)
    if len(ys) < 2:
        return
    gaps = np.diff(ys)
    for i, y in enumerate(ys):
        gap = max(gaps[i - 1] if i > 0 else 0.0, gaps[i] if i < len(gaps) else 0.0)
        ext = inset - end_reach(tool_radius, gap)
        if ext <= 0.0:
            continue
        soft = row_segments(room.soft, y, x_lo, x_hi)
        out = []
        for a, b in rows[y]:
            piece = [(s0, s1) for s0, s1 in soft if s0 <= a + 1e-12 and s1 >= b - 1e-12]
            if piece:
                a, b = max(piece[0][0], a - ext), min(piece[0][1], b + ext)
            out.append((a, b))
        rows[y] = out


def end_links(
    rows: dict[float, list[Segment]],
    regular: tuple[float, ...],
    uncovered: BaseGeometry,
    link_room: BaseGeometry,
    strict: BaseGeometry,
    tool_radius: float,
) -> list[Chain]:
    """Moves between the ends of neighbouring regular lines, at both ends: straight, or along
    the boundary of the `strict` room (`along_boundary`) where the straight move would leave
    `link_room`; kept where the move stays in `link_room` and its footprint sands at least END_LINK_MIN_FOOTPRINT_FRACTION
    of a footprint of `uncovered`.

    The boustrophedon turns along every other pair of ends only: between the other pairs the
    two end discs leave a scallop, which no pass end can reach where the room stops the ends
    (a wall beside the region: on the test object's freeform part 1-2 % of the target). The
    moves are visited where they add no travel (`order_segments`): one between the ends a turn
    joins becomes the turn (along the room's boundary, so in contact where the straight turn
    lifted); one at either end of the tour starts or ends it; the others are left out."""
    min_gain = END_LINK_MIN_FOOTPRINT_FRACTION * np.pi * tool_radius**2
    way_room = _way_room(link_room)
    out: list[Chain] = []
    for a, b in _end_pairs(rows, regular):
        chain = _contact_move(a, b, link_room, way_room, strict, tool_radius)
        if chain is not None and _sands(chain, uncovered, tool_radius) >= min_gain:
            out.append(chain)
    return out


def _contact_move(
    a: tuple[float, float],
    b: tuple[float, float],
    link_room: BaseGeometry,
    way_room: BaseGeometry,
    strict: BaseGeometry,
    tool_radius: float,
) -> Chain | None:
    """The move from ``a`` to ``b`` in contact: straight where it stays in `link_room`, else
    along the `strict` room's boundary where that way stays in ``way_room``; None if neither."""
    if link_room.covers(LineString([a, b])):
        return (a, b)
    way = along_boundary(strict, a, b, tool_radius)
    if way is None or not way_room.covers(LineString(way)):
        return None
    return way


def _sands(chain: Chain, uncovered: BaseGeometry, tool_radius: float) -> float:
    """Area of ``uncovered`` the footprint along ``chain`` sands (m²)."""
    return float(LineString(chain).buffer(tool_radius, quad_segs=16).intersection(uncovered).area)


def corner_moves(
    rows: dict[float, list[Segment]],
    regular: tuple[float, ...],
    uncovered: BaseGeometry,
    link_room: BaseGeometry,
    strict: BaseGeometry,
    tool_radius: float,
) -> list[Chain]:
    """Moves from the ends of the two outer regular lines straight out across the lines (away
    from the neighbouring line) to the `strict` room's point farthest out (`_corner_point`): straight, or along the strict
    room's boundary where the straight move would leave `link_room` (as `end_links`), kept
    where the room reaches at least 0.1 mm beyond the line and the move's footprint sands at least END_LINK_MIN_FOOTPRINT_FRACTION of a
    footprint of `uncovered`; each as (pass end, corner point).

    The outer lines lie where the strict room is whole along them (`Room.span`); where its
    edge runs askew to the lines (the rim inset measured on the surface of a region whose rim
    tilts unevenly: the freeform part's strict room reaches 3-5 mm further out at the ramp's
    wall than at the other end), a straight line cannot follow it, and the corner between the
    outer line's end and the rim was left unsanded, no pass end getting within r of it. The
    move goes out and back (or starts or ends the tour there: `order_segments`)."""
    ys = sorted(y for y in regular if y in rows)
    if not ys:
        return []
    min_gain = END_LINK_MIN_FOOTPRINT_FRACTION * np.pi * tool_radius**2
    way_room = _way_room(link_room)
    out: list[Chain] = []
    outer = [(ys[0], -1.0), (ys[-1], 1.0)] if len(ys) > 1 else [(ys[0], -1.0), (ys[0], 1.0)]
    for y, side in outer:
        for x, inward in ((rows[y][0][0], 1.0), (rows[y][-1][1], -1.0)):
            corner = _corner_point(strict, (x, y), side, inward, tool_radius)
            if corner is None:
                continue
            move = _contact_move((x, y), corner, link_room, way_room, strict, tool_radius)
            if move is not None and _sands(move, uncovered, tool_radius) >= min_gain:
                out.append(move)
    return out


def _corner_point(
    strict: BaseGeometry,
    end: tuple[float, float],
    side: float,
    inward: float,
    tool_radius: float,
) -> tuple[float, float] | None:
    """The vertex of `strict` beyond the outer line through `end` (``side`` +1: above it, -1:
    below), towards the line's inside (``inward``) no further from the end along the line than
    across it (the room's corner beyond the end, not its edge along the line: on the dome's
    round room that would be a move 8-25 mm along the line for 1 mm out), that lies farthest
    out across the lines (of those within 0.1 mm of that, the nearest to the end along the
    line); None when the room reaches less than 0.1 mm beyond the line there."""
    x, y = end
    x_a, x_b = sorted((x, x + inward * tool_radius))
    y_a, y_b = (y, y + tool_radius) if side > 0 else (y - tool_radius, y)
    beyond = strict.intersection(shapely.box(x_a - 1e-9, y_a, x_b + 1e-9, y_b))
    pts = shapely.get_coordinates(shapely.get_exterior_ring(shapely.get_parts(beyond)))
    if len(pts) == 0:
        return None
    out = side * (pts[:, 1] - y)
    cone = np.abs(pts[:, 0] - x) <= out + 1e-9
    pts, out = pts[cone], out[cone]
    if len(pts) == 0 or out.max() < 1e-4:
        return None
    near = pts[out >= out.max() - 1e-4]
    best = near[np.argmin(np.abs(near[:, 0] - x))]
    return (float(best[0]), float(best[1]))


def _end_pairs(
    rows: dict[float, list[Segment]], regular: tuple[float, ...]
) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """The pairs of ends of neighbouring regular lines, (start, start) and (end, end)."""
    ys = sorted(y for y in regular if y in rows)
    return [
        pair
        for y0, y1 in pairwise(ys)
        for pair in (
            ((rows[y0][0][0], y0), (rows[y1][0][0], y1)),
            ((rows[y0][-1][1], y0), (rows[y1][-1][1], y1)),
        )
    ]


def turn_links(
    rows: dict[float, list[Segment]],
    regular: tuple[float, ...],
    link_room: BaseGeometry,
    strict: BaseGeometry,
    tool_radius: float,
    skip: tuple[Chain, ...] | list[Chain] = (),
) -> list[Chain]:
    """Moves along the boundary of the `strict` room between the ends of neighbouring regular
    lines where the straight move would leave `link_room` (`along_boundary`, kept where the
    way stays in the link room), but for the pairs `skip` joins (the end links). Each goes in
    only as the turn between its own two ends (`order_segments`' detours), so a turn beside a
    wall stays in contact whether or not it sands a scallop: `end_links` keeps a move only
    where it does, and the turns it left out lifted (freeform sampled seed 16)."""
    way_room = _way_room(link_room)
    done = {frozenset((c[0], c[-1])) for c in skip}
    out: list[Chain] = []
    for a, b in _end_pairs(rows, regular):
        if frozenset((a, b)) in done or link_room.covers(LineString([a, b])):
            continue
        way = along_boundary(strict, a, b, tool_radius)
        if way is not None and way_room.covers(LineString(way)):
            out.append(way)
    return out


def gap_links(
    rows: dict[float, list[Segment]],
    regular: tuple[float, ...],
    link_room: BaseGeometry,
    strict: BaseGeometry,
    tool_radius: float,
) -> list[Chain]:
    """Moves in contact between neighbouring pieces of each regular line, where the straight
    move would leave `link_room` (a keep-out area or hole cuts the line): along the boundary
    of the `strict` room round the cut (`along_boundary`), kept where the way stays in
    `link_room` and is at most GAP_LINK_MAX_DETOUR_M longer than the straight gap. The pieces
    of a line are visited one after the other (`order_segments`), so each such move replaces
    a lift."""
    way_room = _way_room(link_room)
    out: list[Chain] = []
    for y in sorted(y for y in regular if y in rows):
        for (_, x_end), (x_start, _) in pairwise(rows[y]):
            a, b = (x_end, y), (x_start, y)
            if link_room.covers(LineString([a, b])):
                continue  # the straight move stays on the surface
            way = along_boundary(strict, a, b, tool_radius, x_start - x_end + GAP_LINK_MAX_DETOUR_M)
            if way is not None and way_room.covers(LineString(way)):
                out.append(way)
    return out


def _way_room(link_room: BaseGeometry) -> BaseGeometry:
    """Where a move along the room's boundary (`along_boundary`) may go: `link_room` and the
    BOUNDARY_SIMPLIFY_M by which the simplified way may cut a concave bend of the boundary.
    Checked against `link_room` alone, every way beside a contoured wall that the
    simplification shortened was refused (it runs on the strict room's boundary, which the
    wall's keep-out bounds for the link room too) and the tool lifted: 15 of 20 sampled
    freeform seeds lifted once, each path 0.09 m longer than those of the other five."""
    return link_room.buffer(BOUNDARY_SIMPLIFY_M, quad_segs=4)


#: How far a move along the room's boundary may cut a concave bend of it (`along_boundary`),
#: metres: 0.1 mm of the walls' 3 mm and the keep-out's 6 mm.
BOUNDARY_SIMPLIFY_M = 1e-4


def along_boundary(
    room: BaseGeometry,
    a: tuple[float, float],
    b: tuple[float, float],
    tool_radius: float,
    max_length: float | None = None,
) -> Chain | None:
    """From `a` to `b` along the boundary of `room` (the strict room: the pass ends lie on it,
    or just outside where `extend_row_ends` moved them), the shorter way round, simplified by
    CONTOUR_SIMPLIFY_RADII radii where that stays in the room; None when no ring of the room
    passes within half a radius of both or the way is longer than `max_length` (default
    END_LINK_DETOUR times the straight line).

    A turn between two pass ends beside a wall whose robust edge waves (the freeform part's
    ramp) cannot go straight: the straight line leaves the room between the ends."""
    best = _boundary_way(room, a, b, 0.5 * tool_radius)
    if best is None:
        return None
    chord = float(np.hypot(b[0] - a[0], b[1] - a[1]))
    limit = END_LINK_DETOUR * max(chord, 1e-12) if max_length is None else max_length
    if best.length > limit:
        return None
    simple = best.simplify(CONTOUR_SIMPLIFY_RADII * tool_radius)
    if not room.buffer(1e-7).covers(simple):  # the simplified way cut a bend of the boundary
        # The raw boundary of a finely contoured room (the walls' 0.5 mm level set,
        # planning.walls.wall_keep_out) has a vertex every 0.5 mm, and each became a pose
        # (freeform seed 0: 213 poses 0.02-0.5 mm apart; the feed in contact fell to 0.036
        # m/s): simplified by BOUNDARY_SIMPLIFY_M, the way cuts a concave bend of the room
        # by at most that (Douglas-Peucker keeps within it of the raw way).
        simple = best.simplify(BOUNDARY_SIMPLIFY_M)
    pts = [(float(x), float(y)) for x, y in np.asarray(simple.coords)[:, :2]]
    # exactly the pass ends (the moves join them without a step), no vertex twice
    keep = [a]
    for p in pts[1:-1]:
        if np.hypot(p[0] - keep[-1][0], p[1] - keep[-1][1]) > 1e-6:
            keep.append(p)
    if len(keep) > 1 and np.hypot(b[0] - keep[-1][0], b[1] - keep[-1][1]) <= 1e-6:
        keep.pop()
    return (*keep, b)


def _boundary_way(
    room: BaseGeometry, a: tuple[float, float], b: tuple[float, float], near: float
) -> LineString | None:
    """The shorter way from `a` to `b` along a ring of `room` that passes within `near` of
    both (the ends joined to it by straight pieces), or None."""
    pa, pb = Point(a), Point(b)
    best: LineString | None = None
    for poly in getattr(room, "geoms", [room]):
        if not isinstance(poly, Polygon):
            continue
        for ring in (poly.exterior, *poly.interiors):
            if ring.distance(pa) > near or ring.distance(pb) > near:
                continue
            line = LineString(ring.coords)
            da, db = line.project(pa), line.project(pb)
            lo, hi = min(da, db), max(da, db)
            inner = substring(line, lo, hi)
            outer_way = shapely.line_merge(
                shapely.union(substring(line, hi, line.length), substring(line, 0.0, lo))
            )
            for way in (inner, outer_way):
                if not isinstance(way, LineString) or way.is_empty:
                    continue
                coords = list(way.coords)
                if Point(coords[0]).distance(pa) > Point(coords[-1]).distance(pa):
                    coords = coords[::-1]
                cand = LineString([a, *coords, b])
                if best is None or cand.length < best.length:
                    best = cand
    return best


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
    if surface_room is not None:
        # The rooms of the rim inset on the surface are grid cells simplified by a cell: the
        # strict room can reach beyond the soft one, and `Room.segments`, which keeps a soft
        # piece with the strict pieces inside it, then dropped the whole line (freeform
        # sampled seed 16: 2 of 4 lines, 82.9 mm apart). The strict room is in the soft one
        # (and both in the link room, below).
        parts = [g for g in shapely.get_parts(allowed.intersection(soft)) if g.area > 0.0]
        allowed = parts[0] if len(parts) == 1 else shapely.MultiPolygon(parts)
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
    # Pass ends out to where neighbouring footprints meet at the outline (within the soft room).
    extend_row_ends(rows, regular, room, tool_radius, inset, x_lo - 1.0, x_hi + 1.0)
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
    if surface_room is not None:  # grid cells again: it holds the soft (and strict) room
        link_room = link_room.union(soft)
    link_room = link_room.buffer(1e-7)
    # Moves along the ends of neighbouring lines where their end discs leave a scallop.
    left = fill_target.difference(footprints(rows, tool_radius))
    links = (
        end_links(rows, regular, left, link_room, room.strict, tool_radius)
        if len(regular) > 1
        else []
    )
    # Moves in contact round what cuts a regular line and along the room's boundary for the
    # turns no end link makes, instead of lifts.
    detours = gap_links(rows, regular, link_room, room.strict, tool_radius)
    detours += turn_links(rows, regular, link_room, room.strict, tool_radius, skip=links)
    # Moves from the outer lines' ends into the strict room's corners where its edge runs
    # askew to the lines (the rim inset on the surface; the plane's inset keeps its edge
    # parallel to the outer lines).
    corners: list[Chain] = []
    if surface_room is not None and regular:
        moved = [LineString(c).buffer(tool_radius, quad_segs=16) for c in (*links, *detours)]
        rest = left.difference(shapely.union_all(moved)) if moved else left
        corners = corner_moves(rows, regular, rest, link_room, room.strict, tool_radius)
    return RowPlan(
        rows=rows,
        regular=regular,
        link_room=link_room,
        target=target,
        width_m=float(width),
        ideal_passes=len(ys),
        contours=tuple(contours),
        end_links=tuple(links),
        detours=tuple(detours),
        corners=tuple(corners),
    )


def order_segments(
    rows: dict[float, list[Segment]],
    a: NDArray,
    w: NDArray,
    regular: tuple[float, ...] | None = None,
    contours: tuple[Chain, ...] = (),
    end_links: tuple[Chain, ...] = (),
    max_link: float = float("inf"),
    detours: tuple[Chain, ...] = (),
    corners: tuple[Chain, ...] = (),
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
    rectangle frame) is then inserted whole the same way, as consecutive segments. Each end
    link (`end_links`, a move in contact between two neighbouring pass ends) last, where it
    adds no travel (it becomes the move between those two ends, or starts or ends the tour at
    them), when its ends and both moves to and from it are at most `max_link` apart (the
    longest move that stays on the surface) and without splitting a contour pass; one with no such place is left out
    (it would cost a step along the neighbouring ends and back). Before the end links, each
    detour (`detours`, a move in contact along the room's boundary between two ends:
    `gap_links`, `turn_links`) goes between those two ends where the tour visits them one
    after the other, either way round, when they are at most `max_link` apart (else, or where
    something else was inserted between them, the tool lifts there as before). The pass rank
    numbers the lines (and contour passes) in visiting order; end links and detours get rank
    -1 (they are moves, not passes). Each corner move (`corners`, from a pass end out into
    the room's corner: `corner_moves`) goes in last, rank -1 too: it starts or ends the tour
    where the tour starts or ends at its pass end, else out and back where the tour reaches
    that end.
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
    for i, link in enumerate(detours):
        if dist(link[0], link[-1]) > max_link:
            continue
        for pos in range(1, len(steps)):
            ends = (steps[pos - 1][1], steps[pos][0])
            if ends in ((link[0], link[-1]), (link[-1], link[0])):
                way = list(link) if ends[0] == link[0] else list(link)[::-1]
                steps[pos:pos] = [(p, q, ("detour", i)) for p, q in pairwise(way)]
                break
    for i, link in enumerate(end_links):
        if dist(link[0], link[-1]) > max_link:
            continue  # ends this far apart are no neighbours' to join in contact
        best_l: tuple[float, int, list[Pt]] | None = None
        for pos in range(len(steps) + 1):
            prev = steps[pos - 1][1] if pos > 0 else None
            nxt = steps[pos][0] if pos < len(steps) else None
            if prev is not None and nxt is not None and prev == nxt:
                continue  # inside a contour pass
            for way in (list(link), list(link)[::-1]):
                d_in = dist(prev, way[0]) if prev else 0.0
                d_out = dist(way[-1], nxt) if nxt else 0.0
                if d_in > max_link or d_out > max_link:
                    continue
                cost = d_in + d_out - (dist(prev, nxt) if prev and nxt else 0.0)
                if cost > 1e-9:
                    continue  # it would add travel: a step along the neighbouring ends and back
                if best_l is None or cost < best_l[0] - 1e-12:
                    best_l = (cost, pos, way)
        if best_l is not None:
            _, pos, way = best_l
            steps[pos:pos] = [(p, q, ("end", i)) for p, q in pairwise(way)]
    for i, chain in enumerate(corners):
        pts = [(float(x), float(y)) for x, y in chain]
        if not steps:
            break
        if steps[0][0] == pts[0]:
            way, pos = pts[::-1], 0
        elif steps[-1][1] == pts[0]:
            way, pos = pts, len(steps)
        else:
            at = [k for k in range(len(steps)) if steps[k][0] == pts[0]]
            at += [k + 1 for k in range(len(steps)) if steps[k][1] == pts[0]]
            if not at:
                continue
            way, pos = [*pts, *pts[-2::-1]], min(at)
        steps[pos:pos] = [(p, q, ("corner", i)) for p, q in pairwise(way)]
    segments_uv: list[tuple[NDArray, NDArray]] = []
    seg_pass: list[int] = []
    seg_rect: list[tuple[tuple[float, float], tuple[float, float]]] = []
    rank: dict[object, int] = {}
    for (xs, ys), (xe, ye), key in steps:
        is_link = isinstance(key, tuple) and key[0] in ("end", "detour", "corner")
        if not is_link:
            rank.setdefault(key, len(rank))
        seg_rect.append(((xs, ys), (xe, ye)))
        segments_uv.append((xs * a + ys * w, xe * a + ye * w))
        seg_pass.append(-1 if is_link else rank[key])
    return segments_uv, seg_pass, seg_rect
