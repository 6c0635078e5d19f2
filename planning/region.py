"""The region in the plane frame: its polygon (outer loop minus holes) and where the tool may go.

Polygons are shapely geometries in the 2-D coordinates (u, v) of the region's best-fit plane.
The region comes either from boundary loops (outer loop first, holes after, as
`segmentation.boundary_loops` returns them) or, without loops, from the outline of the points
(a morphological closing: union of discs around the points, shrunk back; holes in the data
wider than about two point spacings survive as holes).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage
from scipy.spatial import cKDTree
from shapely import affinity
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.validation import explain_validity

from planning.checks import check_grid
from planning.errors import PlanningError
from planning.frame import PlaneFrame
from workpieces import as_points

#: A loop is closed when its last-to-first gap is at most this times its longest other edge.
CLOSING_GAP_FACTOR = 1.5
#: Disc radius of the point outline, in median distances to the 8th nearest neighbour.
OUTLINE_RADIUS_SPACINGS = 2.0


@dataclass(frozen=True, eq=False)
class Region2D:
    """A region in plane coordinates: outer outline and holes (kept apart, since the tool may
    overrun the outer edge by the edge policy but must not enter a hole)."""

    outer: BaseGeometry
    holes: tuple[BaseGeometry, ...]

    @property
    def area_shape(self) -> BaseGeometry:
        """The region itself: outer minus holes."""
        if not self.holes:
            return self.outer
        return self.outer.difference(shapely.union_all(list(self.holes)))


def _loop_2d(loop: ArrayLike, index: int, frame: PlaneFrame) -> tuple[NDArray[np.float64], str]:
    """A loop in plane coordinates and a note on any repair made ('' when none).

    Shape and finiteness are checked (a wrong array is a caller's mistake); an artefact of the
    surface — a chain that does not close, fewer than 3 distinct points — is repaired or noted.
    """
    arr = as_points(loop, f"boundary[{index}]", error=PlanningError)
    uv = frame.to_plane(arr)[:, :2]
    if len(uv) >= 2 and np.linalg.norm(uv[-1] - uv[0]) <= 1e-12:
        uv = uv[:-1]  # explicitly closed: first point repeated
    if len(uv) < 3:
        return uv, f"boundary[{index}] has {len(uv)} distinct points: left out"
    edges = np.linalg.norm(np.diff(uv, axis=0), axis=1)
    gap = float(np.linalg.norm(uv[-1] - uv[0]))
    longest = float(edges.max())
    if gap > CLOSING_GAP_FACTOR * longest:
        return uv, (
            f"boundary[{index}] is an open chain (its ends are {gap:.4g} m apart, more than "
            f"{CLOSING_GAP_FACTOR} x its longest edge {longest:.4g} m): closed by a straight line"
        )
    return uv, ""


def _polygonal(geom: BaseGeometry) -> BaseGeometry:
    """The polygonal part of a geometry (make_valid can return lines and points too)."""
    parts = [g for g in getattr(geom, "geoms", [geom]) if isinstance(g, Polygon | MultiPolygon)]
    return shapely.union_all(parts) if parts else Polygon()


def _ring_area(uv: NDArray[np.float64]) -> BaseGeometry:
    """The area a ring encloses, valid: a self-intersecting ring becomes its lobes."""
    return _polygonal(shapely.make_valid(Polygon(uv)))


def split_pieces(shape: BaseGeometry, *, min_area: float = 0.0) -> list[Region2D]:
    """Each polygon of `shape` as a Region2D (its exterior and its holes), largest first;
    polygons of at most `min_area` are left out."""
    pieces = []
    for g in getattr(shape, "geoms", [shape]):
        if not isinstance(g, Polygon) or g.is_empty or g.area <= min_area:
            continue
        pieces.append(
            Region2D(outer=Polygon(g.exterior), holes=tuple(Polygon(ring) for ring in g.interiors))
        )
    return sorted(pieces, key=lambda r: -r.area_shape.area)


#: Pieces of the even-odd union smaller than this (m²) are numerical slivers, not regions.
SLIVER_AREA_M2 = 1e-9


def pieces_from_boundary(
    boundary: Sequence[ArrayLike], frame: PlaneFrame
) -> tuple[list[Region2D], tuple[str, ...]]:
    """The region the loops bound, by the even-odd rule, split into its pieces (largest first).

    A point belongs to the region when it lies inside an odd number of loops, so the loops
    need no roles: an outer loop with holes, several pieces each with their own holes (as
    `segmentation.boundary_loops` lists them), a "hole" that lies outside every outer loop (it
    becomes a piece of its own, usually then dropped as too small), a self-intersecting loop
    (made valid: shapely `make_valid`, its lobes) and an open chain (closed by a straight line)
    all give a valid region. Returns the pieces and notes on every repair made.
    """
    if isinstance(boundary, np.ndarray) and boundary.ndim == 2:
        boundary = [boundary]  # a single (L, 3) loop
    loops = list(boundary)
    if not loops:
        raise PlanningError("boundary must hold at least the outer loop; got an empty list")
    notes = []
    region: BaseGeometry = Polygon()
    cut: list[BaseGeometry] = []  # area a loop removed from the region so far: hole material
    for i, loop in enumerate(loops):
        uv, note = _loop_2d(loop, i, frame)
        if note:
            notes.append(note)
        if len(uv) < 3:
            continue
        ring = Polygon(uv)
        if not ring.is_valid:
            notes.append(
                f"boundary[{i}] is not a simple polygon in the region's plane "
                f"({explain_validity(ring)}): made valid"
            )
        area = _ring_area(uv)
        removed = _polygonal(region.intersection(area))
        if removed.area > SLIVER_AREA_M2:
            cut.append(removed)
        region = region.symmetric_difference(area)
    pieces = split_pieces(_polygonal(region), min_area=SLIVER_AREA_M2)
    if cut:
        # Holes keep their role even where they touch the rim (a notch): the footprint may
        # overrun the outline by the edge policy but never enter a hole.
        hole_parts = [
            g
            for g in getattr(_polygonal(shapely.union_all(cut)), "geoms", [])
            or [_polygonal(shapely.union_all(cut))]
            if g.area > SLIVER_AREA_M2
        ]
        pieces = [
            Region2D(
                outer=p.outer,
                holes=p.holes
                + tuple(
                    h
                    for h in hole_parts
                    if h.distance(p.outer) <= 1e-9 and not any(h.equals(q) for q in p.holes)
                ),
            )
            for p in pieces
        ]
    if not pieces:
        raise PlanningError(
            f"the {len(loops)} boundary loops enclose no area in the region's plane "
            f"(notes: {'; '.join(notes) or 'none'})"
        )
    return pieces, tuple(notes)


def polygon_from_boundary(boundary: Sequence[ArrayLike], frame: PlaneFrame) -> Region2D:
    """The region the loops bound (see `pieces_from_boundary`) as one Region2D: the union of
    the pieces' outlines and all their holes."""
    pieces, _ = pieces_from_boundary(boundary, frame)
    return Region2D(
        outer=shapely.union_all([p.outer for p in pieces]),
        holes=tuple(h for p in pieces for h in p.holes),
    )


#: Grid pitch of the keep-out dilation, as a fraction of the tool radius.
KEEP_OUT_CELLS_PER_RADIUS = 32.0


#: Points whose neighbour distances are measured for the spacing estimate (at most).
SPACING_QUERIES = 1000


def point_spacing(uv: NDArray[np.float64], ks: tuple[int, ...] = (1,)) -> tuple[float, ...]:
    """Median distances of (N, 2) points to their k-th nearest neighbours, for each k in `ks`.

    The medians are taken over at most 1000 query points, every m-th point in lexicographic
    order of the coordinates — a sample that does not depend on the order of the input.
    """
    kmax = int(min(max(ks), len(uv) - 1))
    queries = uv
    if len(uv) > SPACING_QUERIES:
        order = np.lexsort((uv[:, 1], uv[:, 0]))
        queries = uv[order[:: int(np.ceil(len(uv) / SPACING_QUERIES))]]
    d, _ = cKDTree(uv).query(queries, k=kmax + 1)
    out = []
    for k in ks:
        col = d[:, min(k, kmax)]
        positive = col[col > 0]
        if len(positive) == 0:
            raise PlanningError("surface_points all coincide: the region has no extent")
        out.append(float(np.median(positive)))
    return tuple(out)


def _mask_polygon(
    mask: NDArray[np.bool_], origin: NDArray[np.float64], cell: float
) -> BaseGeometry:
    """Union of the grid cells set in `mask` (cell (i, j) centred at origin + (i, j) * cell),
    built from runs along the first axis so the union has few pieces. The union is formed in
    grid units, where cell edges are exact half-integers, so neighbouring runs share edges
    exactly; then it is simplified by one cell and scaled to metres."""
    padded = np.zeros((mask.shape[0] + 2, mask.shape[1]), dtype=np.int8)
    padded[1:-1] = mask
    edges = np.diff(padded, axis=0)  # +1 where a run starts, -1 one past its end
    # nonzero on the transpose orders by column j, then by position: starts and ends pair up.
    start_j, start_k = np.nonzero(edges.T == 1)
    _, end_k = np.nonzero(edges.T == -1)
    boxes = shapely.box(start_k - 0.5, start_j - 0.5, end_k - 0.5, start_j + 0.5)
    grid = shapely.union_all(boxes).simplify(1.0)
    return affinity.affine_transform(grid, [cell, 0.0, 0.0, cell, origin[0], origin[1]])


def polygon_from_points(uv: NDArray[np.float64]) -> Region2D:
    """Concave outline of (N, 2) points: a morphological closing of the point set with discs.

    Discs of radius r = 2 x (median distance to the 8th nearest neighbour) close the gaps
    between neighbouring points — for random (Poisson) samples too, whose largest empty circles
    are several times the nearest-neighbour distance; on a grid of pitch h, r = 2.8 h. The
    dilated set is shrunk by r - s/2 (s: median nearest-neighbour distance), which leaves the
    outline half a spacing outside the outermost points (the area a sample stands for). Holes
    smaller than pi r^2 are gaps of the sampling and are filled; larger ones are holes of the
    region. The closing is computed on an occupancy grid of pitch r/4 with exact Euclidean
    distance transforms (scipy.ndimage) — the union of one shapely disc per point is exact too
    but takes seconds for a few thousand points — and the outline is simplified by one cell, so
    it is within about r/4 of the exact closing and independent of the point order.
    """
    spacing, spacing_8 = point_spacing(uv, (1, 8))
    r = OUTLINE_RADIUS_SPACINGS * spacing_8
    cell = r / 4.0
    pad = int(np.ceil(r / cell)) + 2
    lo = uv.min(axis=0)
    idx = np.round((uv - lo) / cell).astype(np.int64) + pad
    shape = tuple(int(n) for n in idx.max(axis=0) + pad + 1)
    check_grid(shape, cell, "surface_points")
    occupied = np.zeros(shape, dtype=bool)
    occupied[idx[:, 0], idx[:, 1]] = True
    dilated = ndimage.distance_transform_edt(~occupied) <= r / cell
    closed = ndimage.distance_transform_edt(dilated) > (r - 0.5 * spacing) / cell
    labels, n_gaps = ndimage.label(~closed)
    if n_gaps > 1:
        sizes = ndimage.sum_labels(np.ones_like(labels), labels, index=np.arange(1, n_gaps + 1))
        outside = labels[0, 0]
        small = np.flatnonzero(sizes * cell**2 < np.pi * r**2) + 1
        closed |= np.isin(labels, small[small != outside])
    if not closed.any():
        raise PlanningError("surface_points give an empty outline")
    origin = lo - pad * cell
    outline = _mask_polygon(closed, origin, cell)
    geoms = list(getattr(outline, "geoms", [outline]))
    shells = shapely.union_all([Polygon(g.exterior) for g in geoms])
    holes = tuple(Polygon(ring) for g in geoms for ring in g.interiors)
    return Region2D(outer=shells, holes=holes)


def forbidden_region(
    region: Region2D, *, hole_clearance_m: float, keep_out: BaseGeometry | None = None
) -> BaseGeometry | None:
    """Where the tool centre may not go because its footprint would enter a hole (holes grown
    by `hole_clearance_m`) or touch a keep-out point (`keep_out`, already grown)."""
    parts = []
    if region.holes:
        # Buffer arcs are polygons inscribed in the true arcs: grow by the circumscribing radius
        # so that no allowed point comes closer than hole_clearance_m to a hole.
        grow = hole_clearance_m / np.cos(np.pi / (4 * 16))
        parts.append(shapely.union_all(list(region.holes)).buffer(grow, quad_segs=16))
    if keep_out is not None and not keep_out.is_empty:
        parts.append(keep_out)
    return shapely.union_all(parts) if parts else None


def allowed_region(
    region: Region2D,
    *,
    inset_m: float,
    hole_clearance_m: float,
    keep_out: BaseGeometry | None = None,
) -> BaseGeometry:
    """Where the tool centre may go: the outer outline shrunk by `inset_m`, minus
    `forbidden_region`."""
    allowed = region.outer.buffer(-inset_m, quad_segs=16)
    forbidden = forbidden_region(region, hole_clearance_m=hole_clearance_m, keep_out=keep_out)
    return allowed if forbidden is None else allowed.difference(forbidden)


def keep_out_shape(uv: NDArray[np.float64], radius_m: float) -> BaseGeometry:
    """Everything within `radius_m` of the (P, 2) keep-out points: the places a footprint of
    that radius centred there would touch one of them. Exact Euclidean dilation on a grid of
    pitch radius/32 (scipy.ndimage), grown by 1.5 extra cells (about 3 % of the radius) so
    the grid never under-covers; a union of one shapely disc per point gives the same set but
    is far slower."""
    cell = radius_m / KEEP_OUT_CELLS_PER_RADIUS
    pad = int(np.ceil(radius_m / cell)) + 3
    lo = uv.min(axis=0)
    idx = np.round((uv - lo) / cell).astype(np.int64) + pad
    shape = tuple(int(n) for n in idx.max(axis=0) + pad + 1)
    check_grid(shape, cell, "the keep-out points")
    occupied = np.zeros(shape, dtype=bool)
    occupied[idx[:, 0], idx[:, 1]] = True
    grown = ndimage.distance_transform_edt(~occupied) <= radius_m / cell + 1.5
    return _mask_polygon(grown, lo - pad * cell, cell)
