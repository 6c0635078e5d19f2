"""Where the tool centre may go, in the rectangle frame: the room and its cuts along a row."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from shapely import affinity
from shapely.geometry import LineString
from shapely.geometry.base import BaseGeometry

from planning.checks import check_grid

__all__ = [
    "RIM_TILTED_SHARE",
    "RIM_TILT_MIN_RAD",
    "ROW_MIN_SHARE",
    "Room",
    "Segment",
    "SurfaceInset",
    "row_segments",
    "surface_inset",
    "to_rect",
]

#: Where the surface at the region's rim tilts more than this from the region's plane, the
#: tool centre's inset from the rim is measured on the surface (3D distance from the rim),
#: not in the plane: on the test object's dome (rim at 70 deg) the in-plane 2 cm kept the pad
#: centres within 38 deg of the top and 0.78 of the cap within the pad's reach (measured
#: planned coverage 0.68, none beyond 65 deg). A flat region (box top, seat) keeps the plane's.
RIM_TILT_MIN_RAD = math.radians(20.0)
#: ... along at least this share of the rim (the flat top's reconstructed edge tilts at a
#: few points; with any one point its raster changed: coverage 0.988 -> 0.978 over 3 seeds).
RIM_TILTED_SHARE = 0.25
#: Grid pitch of the surface inset, in pad radii.
SURFACE_INSET_CELLS_PER_RADIUS = 8.0

#: plane points (Q, 2) -> (surface points (Q, 3), outward unit normals (Q, 3))
Lift = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]
#: inset (metres, measured on the surface) -> where the tool centre may be, plane frame
SurfaceInset = Callable[[float], BaseGeometry]

#: The outermost raster lines lie where the strict room covers at least this share of the
#: soft room's cross-section (see `Room.span`).
ROW_MIN_SHARE = 0.95
#: Cross-sections sampled per metre across the raster direction (1 mm apart).
_SPAN_SAMPLES_PER_M = 1000

Segment = tuple[float, float]  # (x_start, x_end) along the raster axis in the rectangle frame


def to_rect(geom: BaseGeometry, a: NDArray[np.float64], w: NDArray[np.float64]) -> BaseGeometry:
    """Plane (u, v) -> rectangle frame (x along the raster axis a, y along w)."""
    return affinity.affine_transform(geom, [a[0], a[1], w[0], w[1], 0.0, 0.0])


def row_segments(allowed: BaseGeometry, y: float, x_lo: float, x_hi: float) -> list[Segment]:
    """Pieces of the line at height y inside `allowed`, sorted by x."""
    cut = allowed.intersection(LineString([(x_lo, y), (x_hi, y)]))
    segs: list[Segment] = []
    for g in getattr(cut, "geoms", [cut]):
        if g.is_empty:
            continue
        xs = np.asarray(g.coords)[:, 0]
        segs.append((float(xs.min()), float(xs.max())))
    return sorted(segs)


@dataclass(frozen=True)
class Room:
    """Where the tool centre may go: `strict` keeps e = R - v from the outline, `soft`
    max(0, R - 1.5 v); both keep the footprint out of holes and off keep-out points."""

    strict: BaseGeometry
    soft: BaseGeometry
    end_slack: float = 0.0
    """How much shorter than the soft room the strict room is at each end of a whole row
    (the difference of their insets, v / 2): `span` allows it on top of ROW_MIN_SHARE."""

    def segments(self, y: float, x_lo: float, x_hi: float) -> list[Segment]:
        """Pieces of the line at height y: the soft pieces, each trimmed to the extent of the
        strict room inside it. A wiggle of the outline that dents the strict room without
        denting the soft room thus does not cut the pass; pass ends stay e from the outline."""
        strict = row_segments(self.strict, y, x_lo, x_hi)
        out = []
        for a, b in row_segments(self.soft, y, x_lo, x_hi):
            inside = [(s0, s1) for s0, s1 in strict if s0 >= a - 1e-12 and s1 <= b + 1e-12]
            if inside:
                out.append((min(s[0] for s in inside), max(s[1] for s in inside)))
        return out

    def span(self, y_lo: float, y_hi: float, x_lo: float, x_hi: float) -> tuple[float, float]:
        """The lowest and highest y in [y_lo, y_hi] where the strict room covers at least
        ROW_MIN_SHARE of the soft room's cross-section less `end_slack` at both ends
        (sampled 1 mm apart, then one sample further in). Without the slack a short row
        (the chair's seat, 0.2 m) fails the share everywhere but where the outline happens
        to wiggle, and the outer lines end up a millimetre apart.

        The outer raster lines go no further out than this. A line where the strict room
        ends meets it only in scraps (wherever the outline happens to wiggle out), and
        `segments` would trim it to whatever scraps there are, leaving the rest of its length
        to fill passes that change with every wiggle of the outline."""
        n = max(2, int(np.ceil((y_hi - y_lo) * _SPAN_SAMPLES_PER_M)) + 1)
        ys = np.linspace(y_lo, y_hi, n)
        lines = shapely.linestrings(
            np.stack([np.c_[np.full(n, x_lo), ys], np.c_[np.full(n, x_hi), ys]], axis=1)
        )
        strict = shapely.length(shapely.intersection(lines, self.strict))
        soft = shapely.length(shapely.intersection(lines, self.soft))
        ok = np.flatnonzero(
            (soft > 0.0) & (strict >= ROW_MIN_SHARE * (soft - 2.0 * self.end_slack))
        )
        if len(ok) == 0:
            return y_lo, y_hi
        lo, hi = min(ok[0] + 1, ok[-1]), max(ok[-1] - 1, ok[0])
        return float(ys[lo]), float(ys[hi])


def surface_inset(
    outer: BaseGeometry,
    lift: Lift,
    plane_normal: NDArray[np.float64],
    tool_radius: float,
) -> SurfaceInset | None:
    """The room within a given inset of the rim of ``outer`` (a plane-frame outline),
    measured on the surface: the plane points whose surface point (``lift``) lies at least
    that far (3D) from every point of the lifted rim; None when the surface along all but
    RIM_TILTED_SHARE of the rim tilts less than RIM_TILT_MIN_RAD from the plane (``plane_normal``, world), where the plane's
    inset is the surface's.

    The rim is the outline's exterior, 0.5 mm apart; the field is sampled every tool_radius /
    SURFACE_INSET_CELLS_PER_RADIUS and a room is the union of the cells far enough in.
    """
    polys = [g for g in getattr(outer, "geoms", [outer]) if not g.is_empty]
    if not polys:
        return None
    rim_uv = []
    for g in polys:
        ring = LineString(g.exterior.coords)
        n = max(8, math.ceil(ring.length / 5e-4))
        pts = shapely.line_interpolate_point(ring, np.linspace(0.0, ring.length, n))
        rim_uv.append(shapely.get_coordinates(pts))
    rim_p, rim_n = lift(np.concatenate(rim_uv))
    nz = np.asarray(plane_normal, dtype=float)
    cos = np.abs(rim_n @ (nz / np.linalg.norm(nz)))
    if float(np.quantile(cos, RIM_TILTED_SHARE)) >= math.cos(RIM_TILT_MIN_RAD):
        return None
    cell = tool_radius / SURFACE_INSET_CELLS_PER_RADIUS
    x0, y0, x1, y1 = outer.bounds
    nx = math.ceil((x1 - x0) / cell) + 1
    ny = math.ceil((y1 - y0) / cell) + 1
    check_grid((nx, ny), cell, "the surface inset of the rim")
    gi, gj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    xy = np.column_stack([x0 + gi.ravel() * cell, y0 + gj.ravel() * cell])
    inside = shapely.contains_xy(outer, xy[:, 0], xy[:, 1])
    dist = np.full(len(xy), -1.0)
    if inside.any():
        p, _ = lift(xy[inside])
        dist[inside] = cKDTree(rim_p).query(p)[0]
    field = dist.reshape(nx, ny)
    origin = np.array([x0, y0])

    def room(inset_m: float) -> BaseGeometry:
        from planning.region import _mask_polygon  # region imports room's neighbours

        mask = field >= inset_m
        if not mask.any():
            return shapely.Polygon()
        return _mask_polygon(mask, origin, cell)

    return room
