"""Fill passes: extra passes over pieces of the region the regular passes leave uncovered.

Two kinds: contour passes (`contour_passes`), where the tool centre follows the boundary of
the room along a strip the raster lines leave at the rim (a pass end pulled in by a dent of
the outline, a keep-out boundary that waves, a pass that `Room.span` moved in), so the pad's
edge runs along the rim as a finishing engineer's edge pass does; then row fills
(`fill_rows`), parallel to the raster lines, over what is still uncovered.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points

from planning.room import Room, Segment

__all__ = [
    "CONTOUR_MIN_GAIN_RADII",
    "CONTOUR_REACH_RADII",
    "FILL_MIN_FOOTPRINT_FRACTION",
    "FILL_MIN_GAIN_FRACTION",
    "FILL_ROUNDS",
    "Chain",
    "contour_passes",
    "fill_rows",
    "footprints",
    "merge",
    "trace_footprints",
]

#: Uncovered pieces smaller than this fraction of a footprint get no fill pass.
FILL_MIN_FOOTPRINT_FRACTION = 0.05
#: A fill pass must sand at least this fraction of the new area a full swath (2 r wide)
#: along its length would (else it mostly runs over what a neighbouring pass already
#: covers). Measured on the swath, not the footprint's whole area: a short pass next to a
#: keep-out area has its end discs under it too, which would hold it to a far stricter rule.
FILL_MIN_GAIN_FRACTION = 0.1
#: Pieces of a fill pass shorter than this many tool radii are left out.
FILL_MIN_LENGTH_RADII = 0.25
#: Rounds of fill passes.
FILL_ROUNDS = 3
#: A contour pass runs where its centre is within this many tool radii of an uncovered piece
#: (its footprint overlaps the piece by at least a lens 0.1 radius deep there).
CONTOUR_REACH_RADII = 0.9
#: A contour pass must sand, per metre of its length, at least this many tool radii of new
#: width on average (a strip 1/10 of the footprint wide along it), else it mostly repeats the
#: edge pass beside it.
CONTOUR_MIN_GAIN_RADII = 0.1
#: The room's boundary is taken this many tool radii inside the room, then simplified by
#: as much: the simplified chain stays in the room.
CONTOUR_SIMPLIFY_RADII = 0.02

Chain = tuple[tuple[float, float], ...]  # a contour pass: its vertices (x, y), rectangle frame
#: Besides the lines nearest the piece's centroid and edges, candidate fill lines are tried
#: this many tool radii apart across the piece.
FILL_CANDIDATE_STEP_RADII = 0.05


def footprints(rows: dict[float, list[Segment]], radius: float) -> BaseGeometry:
    """Area swept by a pad of `radius` along every segment of `rows` (y -> segments)."""
    lines = [
        LineString([(x0, y), (x1, y)]) if x1 > x0 else Point(x0, y)
        for y, segs in rows.items()
        for x0, x1 in segs
    ]
    return shapely.union_all(shapely.buffer(lines, radius, quad_segs=16))


def trace_footprints(chains: list[Chain], radius: float) -> BaseGeometry:
    """Area swept by a pad of `radius` along every chain."""
    if not chains:
        return Polygon()
    return shapely.union_all(shapely.buffer([LineString(c) for c in chains], radius, quad_segs=16))


def _lines(geom: BaseGeometry) -> list[LineString]:
    """The LineStrings of a (multi-part, mixed) geometry, merged where they join."""
    parts = [
        g for g in getattr(geom, "geoms", [geom]) if isinstance(g, LineString | MultiLineString)
    ]
    if not parts:
        return []
    merged = shapely.line_merge(shapely.union_all(parts))
    return [g for g in getattr(merged, "geoms", [merged]) if isinstance(g, LineString)]


def contour_passes(
    rows: dict[float, list[Segment]], target: BaseGeometry, room: Room, radius: float
) -> list[Chain]:
    """Passes along the boundary of the strict room where the `rows` leave pieces of `target`
    uncovered (pieces larger than FILL_MIN_FOOTPRINT_FRACTION of a footprint).

    The tool centre on the room's boundary is as far out as the centre may go: e from the
    outline (the pad overruns it by v), tool_radius + margin from keep-out points. A chain is
    the stretch of that boundary within CONTOUR_REACH_RADII of a piece; it is kept when it is
    at least FILL_MIN_LENGTH_RADII long and sands at least CONTOUR_MIN_GAIN_RADII * radius of
    new width per unit length (and more than the smallest piece)."""
    min_area = FILL_MIN_FOOTPRINT_FRACTION * np.pi * radius**2
    uncovered = target.difference(footprints(rows, radius)) if rows else target
    pieces = [g for g in getattr(uncovered, "geoms", [uncovered]) if g.area > min_area]
    if not pieces or room.strict.is_empty:
        return []
    tol = CONTOUR_SIMPLIFY_RADII * radius
    inner = room.strict.buffer(-tol, quad_segs=16)
    if inner.is_empty:
        return []
    near = shapely.union_all([p.buffer(CONTOUR_REACH_RADII * radius, quad_segs=16) for p in pieces])
    chains: list[Chain] = []
    for line in _lines(inner.boundary.intersection(near)):
        if line.length < FILL_MIN_LENGTH_RADII * radius:
            continue
        line = line.simplify(tol)
        gain = line.buffer(radius, quad_segs=16).intersection(uncovered).area
        if gain <= min_area or gain < CONTOUR_MIN_GAIN_RADII * radius * line.length:
            continue
        chains.append(tuple((float(x), float(y)) for x, y in np.asarray(line.coords)[:, :2]))
    return chains


def merge(segs: list[Segment]) -> list[Segment]:
    """`segs` sorted, with overlapping or touching segments joined."""
    out: list[Segment] = []
    for x0, x1 in sorted(segs):
        if out and x0 <= out[-1][1] + 1e-9:
            out[-1] = (out[-1][0], max(out[-1][1], x1))
        else:
            out.append((x0, x1))
    return out


def _best_fill(
    piece: BaseGeometry, room: Room, radius: float, min_area: float
) -> tuple[float, list[Segment]] | None:
    """The fill pass over `piece` that sands most of it: candidate lines through the room
    nearest to the piece's centroid and to the middles of its lower and upper edges."""
    x0, y0, x1, y1 = piece.bounds
    window = room.strict.intersection(box(x0 - radius, -1e9, x1 + radius, 1e9))
    if window.is_empty:
        return None
    c = piece.centroid
    best: tuple[float, float, list[Segment]] | None = None
    candidates = [
        float(nearest_points(window, target)[0].y) for target in (c, Point(c.x, y0), Point(c.x, y1))
    ]
    # ... and lines every FILL_CANDIDATE_STEP_RADII radii through the room within reach of
    # the piece: the line nearest the centroid can miss a strip along a keep-out area that a
    # line at the room's edge there covers whole.
    w0, w1 = max(window.bounds[1], y0 - radius), min(window.bounds[3], y1 + radius)
    if w1 > w0:
        n = int(np.ceil((w1 - w0) / (FILL_CANDIDATE_STEP_RADII * radius))) + 1
        candidates += [float(y) for y in np.linspace(w0, w1, n)]
    for y in candidates:
        # Each piece of the line trimmed to the piece's extent along it: the pass point
        # nearest to any point of the piece is then still on the pass, so the gain is the
        # same for less travel.
        segs = []
        for a, b in room.segments(y, x0 - radius, x1 + radius):
            a2 = min(max(a, x0), b)
            segs.append((a2, max(min(b, x1), a2)))
        # A piece of a fill pass shorter than a quarter radius adds little but a lift.
        segs = [(a, b) for a, b in segs if b - a >= FILL_MIN_LENGTH_RADII * radius]
        if not segs:
            continue
        swept = footprints({y: segs}, radius)
        gain = swept.intersection(piece).area
        length = sum(b - a for a, b in segs)
        if gain <= min_area or gain < FILL_MIN_GAIN_FRACTION * 2.0 * radius * length:
            continue
        if best is None or gain > best[0] + 1e-12:
            best = (gain, y, segs)
    return None if best is None else (best[1], best[2])


def fill_rows(
    rows: dict[float, list[Segment]],
    target: BaseGeometry,
    room: Room,
    radius: float,
) -> None:
    """Add passes over uncovered pieces of `target` (see module docstring), in place."""
    min_area = FILL_MIN_FOOTPRINT_FRACTION * np.pi * radius**2
    for _ in range(FILL_ROUNDS):
        uncovered = target.difference(footprints(rows, radius))
        pieces = [g for g in getattr(uncovered, "geoms", [uncovered]) if g.area > min_area]
        added = False
        for piece in sorted(pieces, key=lambda g: (g.bounds[1], g.bounds[0])):
            best = _best_fill(piece, room, radius, min_area)
            if best is None:
                continue
            y, segs = best
            match = next((k for k in rows if abs(k - y) <= 1e-9), y)
            rows[match] = merge(rows.get(match, []) + segs)
            added = True
        if not added:
            return
