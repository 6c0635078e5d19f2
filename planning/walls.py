"""Walls: what stands proud beside the region but is no excluded region, and its robust edge.

A keep-out point of an excluded region (the box's corner protectors) keeps the pad
``tool_radius + keep_out_margin_m`` away: the margin is the tolerance with which a validation
attributes a pad contact to an excluded region (6 mm), plus the sensor's noise. A wall of the
workpiece beside the region (the block beside the test object's slope, the ramp beside its
freeform part) is no excluded region: the pad may sand right up to it and must only not
touch it. So walls get a smaller clearance (`WALL_CLEARANCE_M`), measured from a robust
estimate of where the wall begins, not from its nearest noisy point: a scanned edge frays
towards the region by the noise (2 mm on the block's top edge under the RGB-D noise), and the
nearest point would decide alone.

The robust edge (`robust_edge`): around each wall point, in the region's plane, the wall
points within `EDGE_RADIUS_M`; their mean lies behind the edge, so the direction from it to
the point points out of the wall. A point further out along that direction than the
`EDGE_QUANTILE` of its neighbours' offsets is moved back to it. On a straight edge of evenly
spread points the quantile lies 0.04 radii (0.4 mm) behind the true edge; the clearance
covers that and the tracking of the compliant pad.

The keep-out beside a wall (`wall_keep_out`) is the set of tool centres within
``tool_radius + WALL_CLEARANCE_M`` of an edge point, to a few micrometres: the distance to the
nearest point, exact on a grid of pitch `WALL_GRID_PITCH_M`, contoured at that radius with
linear interpolation (`level_set`). The excluded regions' grid dilation
(`planning.region.keep_out_shape`) grows its set by 1.5 cells (about 1.3 mm for the 50 mm
pad) so as never to under-cover, which with a 2 mm clearance left a strip along every wall
(session 6: for a 2 mm clearance the pad kept 3.4 mm from the slope's block without the
tool stack, 3-6 mm with it).

The pad is tilted (`PadTilt`): on a curved region its axis leans from the region's normal,
and a tilted pad reaches less far in the plane than its radius. Seen in the plane the pad
(a disc of radius r and thickness T on the axis a, whose in-plane part is g, |g| = sin of the
tilt) reaches r sqrt(1 - (g . e)²) + T max(g . e, 0) in the direction e; a wall point q at
v = q - c from the pad centre c is then kept out by the pad's reach towards it instead of r:
the keep-out is contoured on f(c) = min over q of |v| - reach(v / |v|) + r (= |v| untilted),
which keeps the clearance from the pad's shadow in the plane, exactly towards each point
and so never less than it (a point beyond its direction's reach is clear of the convex
shadow). The executed axis may lag the planned one by a tilt lambda
(`planning.clearance.lag_tilt`): g . e then ranges over g . e -+ sin lambda, and the reach is
taken at its worst. On the freeform part the pad leans 12-13 degrees from the plane's normal
at the ramp's wall (away from it), so it reaches 0.6 mm less far towards it (session 8);
the wall's face below its scanned top edge is assumed, as before, to stand along the plane's
normal.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import cast

import contourpy
import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from planning.checks import check_grid
from planning.errors import PlanningError

__all__ = [
    "EDGE_QUANTILE",
    "EDGE_RADIUS_M",
    "WALL_CLEARANCE_M",
    "WALL_GRID_PITCH_M",
    "PadTilt",
    "level_set",
    "robust_edge",
    "wall_keep_out",
]

#: The pad keeps this far from the robust edge of a wall (metres): no excluded region, so
#: only the pad's tracking and the edge estimate's error need room. 3 mm since the keep-out
#: is exact (session 6): with 2 mm the pad came 1.5 mm from the block's true face on slope
#: seed 6 (the robust edge 0.5 mm behind it) and the sander body touched it in MuJoCo;
#: before, the grids' slack added 1.3-4 mm to the 2 mm.
WALL_CLEARANCE_M = 0.003
#: Neighbourhood of a wall point for its edge estimate (metres, in the plane) ...
EDGE_RADIUS_M = 0.01
#: ... and the quantile of the neighbours' offsets taken as the edge.
EDGE_QUANTILE = 0.95
#: A point with fewer neighbours than this (itself included) keeps its place.
_EDGE_MIN_NEIGHBOURS = 8
#: The neighbourhood is at most this many nearest points (a 1 cm disc of a 2 mm-spaced scan
#: holds ~80; the nearest 64 reach ~0.9 of its radius).
_EDGE_NEIGHBOURS = 64


def robust_edge(
    uv: ArrayLike, *, radius_m: float = EDGE_RADIUS_M, quantile: float = EDGE_QUANTILE
) -> NDArray[np.float64]:
    """(P, 2) the wall points ``uv`` (P, 2), in the region's plane, with each point that
    frays out of the wall moved back to the robust edge of its neighbourhood (see the module
    docstring). Points are only ever moved back into the wall, never out of it; a point with
    fewer than 8 neighbours within `radius_m` keeps its place (it may be the whole wall)."""
    pts = np.asarray(uv, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.isfinite(pts).all():
        raise PlanningError(f"wall points must be finite (P, 2) plane points; got {pts.shape}")
    if not (np.isfinite(radius_m) and radius_m > 0):
        raise PlanningError(f"radius_m must be > 0 m; got {radius_m!r}")
    if not 0.5 <= quantile <= 1.0:
        raise PlanningError(f"quantile must be in [0.5, 1]; got {quantile!r}")
    out = pts.copy()
    if len(pts) < _EDGE_MIN_NEIGHBOURS:
        return out
    k = min(_EDGE_NEIGHBOURS, len(pts))
    d, j = cKDTree(pts).query(pts, k=k, distance_upper_bound=radius_m)
    d, j = d.reshape(len(pts), k), j.reshape(len(pts), k)
    ok = np.isfinite(d)
    q = pts[np.where(ok, j, 0)]  # (P, k, 2)
    count = ok.sum(axis=1)
    mean = (q * ok[:, :, None]).sum(axis=1) / np.maximum(count, 1)[:, None]
    out_dir = pts - mean
    length = np.linalg.norm(out_dir, axis=1)
    out_dir /= np.maximum(length, 1e-12)[:, None]
    offsets = np.where(ok, np.einsum("pkj,pj->pk", q - mean[:, None, :], out_dir), np.nan)
    edge = np.nanquantile(offsets, quantile, axis=1)
    move = (count >= _EDGE_MIN_NEIGHBOURS) & (length > 1e-12) & (length > edge)
    out[move] = mean[move] + edge[move, None] * out_dir[move]
    return out


#: Grid pitch of the wall keep-out's distance field (metres): the contour's error is about
#: pitch² / (8 radius), 1 µm for the 50 mm pad.
WALL_GRID_PITCH_M = 0.0005
#: The tilted pad's reach is evaluated at the nodes whose distance to the nearest wall point
#: lies within this below the keep-out's radius (metres); nodes deeper inside stay kept out
#: (the reach is shorter than r by more only beyond a 33 degree tilt, for the 50 mm pad).
TILT_BAND_M = 0.004


@dataclass(frozen=True)
class PadTilt:
    """The pad's tilt over the region's plane, for the wall keep-out (module docstring).

    Attributes:
        radius_m: the pad's radius.
        thickness_m: the pad's thickness along its axis (the stack above it is checked in
            3-D on its own).
        axis: (Q, 2) plane points -> (Q, 3) the pad's unit axis there, in the plane frame
            (u, v, normal).
        lag: optional (Q, 2) plane points -> (Q,) the tilt (rad) by which the executed axis
            may lag the planned one there.
    """

    radius_m: float
    thickness_m: float
    axis: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    lag: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.radius_m) and self.radius_m > 0):
            raise PlanningError(f"PadTilt.radius_m must be > 0 m; got {self.radius_m!r}")
        if not (np.isfinite(self.thickness_m) and self.thickness_m >= 0):
            raise PlanningError(f"PadTilt.thickness_m must be >= 0 m; got {self.thickness_m!r}")

    def lean(self, nodes: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(Q, 2) the in-plane part g of the pad's axis at the plane points ``nodes`` (Q, 2)
        and (Q,) the sine of its lag there."""
        a = np.asarray(self.axis(nodes), dtype=float)
        if a.shape != (len(nodes), 3) or not np.isfinite(a).all():
            raise PlanningError(f"PadTilt.axis must give finite (Q, 3) axes; got {a.shape}")
        g = a[:, :2] / np.maximum(np.linalg.norm(a, axis=1), 1e-12)[:, None]
        lag = np.zeros(len(nodes)) if self.lag is None else np.asarray(self.lag(nodes), float)
        return g, np.sin(np.clip(lag, 0.0, np.pi / 2))

    def reach(
        self, g: NDArray[np.float64], sin_lag: NDArray[np.float64], e: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """(N,) how far the pad whose axis leans by ``g`` (N, 2) (lag ``sin_lag`` (N,),
        `lean`) reaches in the plane along the unit directions ``e`` (N, 2), on every axis
        within the lag of the planned one."""
        ge = np.einsum("nj,nj->n", g, e)
        low = np.minimum(np.maximum(np.abs(ge) - sin_lag, 0.0), 1.0)
        return self.radius_m * np.sqrt(1.0 - low**2) + self.thickness_m * np.maximum(
            ge + sin_lag, 0.0
        )

    def longest(self, g: NDArray[np.float64], sin_lag: NDArray[np.float64]) -> NDArray[np.float64]:
        """(N,) the most the pad reaches in any direction: r sqrt(1 - s²) + T s over
        s = g . e <= |g| + sin lag, which peaks at s = T / sqrt(r² + T²)."""
        r, t = self.radius_m, self.thickness_m
        s = np.minimum(np.linalg.norm(g, axis=1) + sin_lag, t / math.hypot(r, t))
        return r * np.sqrt(1.0 - s**2) + t * s


def level_set(
    values: NDArray[np.float64], origin: ArrayLike, pitch: float, level: float
) -> BaseGeometry:
    """The region where the field ``values`` (nx, ny), sampled at ``origin + (i, j) * pitch``,
    is below ``level``, as polygons (linear interpolation between the nodes, contourpy's
    marching squares); nodes of value NaN or inf count as above it. Between two nodes the
    boundary lies where the straight line between their values crosses the level: for a
    distance field (convex between its kinks) that is at most pitch² / (8 distance) inside
    the true boundary, so callers raise the level by that much."""
    z = np.asarray(values, dtype=float)
    top = float(level) + 1.0
    z = np.where(np.isfinite(z), np.minimum(z, top), top)
    nx, ny = z.shape
    x0, y0 = (float(c) for c in np.asarray(origin, dtype=float))
    xs = x0 + pitch * np.arange(nx)
    ys = y0 + pitch * np.arange(ny)
    gen = contourpy.contour_generator(xs, ys, z.T, fill_type="OuterOffset")
    if float(np.min(z)) >= level:
        return Polygon()
    filled = gen.filled(float(np.min(z)) - 1.0, float(level))
    # FillType.OuterOffset: per polygon its points and the offsets of its rings
    points = cast("list[NDArray[np.float64]]", filled[0])
    offsets = cast("list[NDArray[np.intp]]", filled[1])
    polys = []
    for pts, off in zip(points, offsets, strict=True):
        rings = [pts[a:b] for a, b in itertools.pairwise(off.tolist())]
        rings = [r for r in rings if len(r) >= 4]
        if rings:
            polys.append(Polygon(rings[0], rings[1:]))
    if not polys:
        return Polygon()
    return shapely.union_all(shapely.make_valid(np.asarray(polys, dtype=object)))


def wall_keep_out(
    uv: ArrayLike,
    radius_m: float,
    within: tuple[float, float, float, float] | None = None,
    *,
    tilt: PadTilt | None = None,
) -> BaseGeometry:
    """Everything within ``radius_m`` of the (P, 2) wall points ``uv`` (plane frame), as
    polygons that cover the exact union of discs to within 1e-6 m (see the module
    docstring); ``within`` (x0, y0, x1, y1) limits it to where it matters (the region's
    bounds), else the points' bounds grown by the radius. With ``tilt`` the pad centres
    whose tilted pad comes within ``radius_m - tilt.radius_m`` of a wall point in the plane
    (the module docstring), which the discs contain."""
    pts = np.asarray(uv, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.isfinite(pts).all():
        raise PlanningError(f"wall points must be finite (P, 2) plane points; got {pts.shape}")
    if not (np.isfinite(radius_m) and radius_m > 0):
        raise PlanningError(f"radius_m must be > 0 m; got {radius_m!r}")
    if len(pts) == 0:
        return Polygon()
    h = WALL_GRID_PITCH_M
    # a tilted pad's thick rim reaches up to its thickness beyond its radius
    grow = radius_m + (tilt.thickness_m if tilt is not None else 0.0)
    lo = pts.min(axis=0) - grow - 2.0 * h
    hi = pts.max(axis=0) + grow + 2.0 * h
    if within is not None:
        lo = np.maximum(lo, np.asarray(within[:2], dtype=float) - 2.0 * h)
        hi = np.minimum(hi, np.asarray(within[2:], dtype=float) + 2.0 * h)
        if np.any(hi <= lo):
            return Polygon()
    n = np.ceil((hi - lo) / h).astype(int) + 1
    check_grid((int(n[0]), int(n[1])), h, "the wall keep-out")
    gi, gj = np.meshgrid(np.arange(n[0]), np.arange(n[1]), indexing="ij")
    nodes = lo + h * np.column_stack([gi.ravel(), gj.ravel()])
    # Nodes farther than this are never next to a node inside (the field is 1-Lipschitz).
    d, _ = cKDTree(pts).query(nodes, distance_upper_bound=grow + 3.0 * h)
    if tilt is not None:
        d = _tilted_field(pts, nodes, d, radius_m, tilt)
    # A straight contour segment between two nodes cuts inside the arc by <= pitch² / (4 r).
    tol = h * h / radius_m
    return level_set(d.reshape(int(n[0]), int(n[1])), lo, h, radius_m + tol)


def _tilted_field(
    pts: NDArray[np.float64],
    nodes: NDArray[np.float64],
    d: NDArray[np.float64],
    radius_m: float,
    tilt: PadTilt,
) -> NDArray[np.float64]:
    """The field d (distance to the nearest wall point) with, at the nodes within
    TILT_BAND_M below ``radius_m`` of it, min over the nearest wall points of
    |v| - reach + r instead (module docstring), over the points that can decide it."""
    if tilt.radius_m > radius_m:
        raise PlanningError(
            f"the pad's radius {tilt.radius_m} m exceeds the keep-out's radius {radius_m} m"
        )
    band = np.flatnonzero(np.isfinite(d) & (d > radius_m - TILT_BAND_M))
    if not len(band):
        return d
    g, sl = tilt.lean(nodes[band])
    # the nearest point's value is at most d + r - shortest reach; a point beyond that plus
    # the longest reach's excess over r cannot undercut it
    shortest = tilt.radius_m * np.sqrt(1.0 - np.minimum(np.linalg.norm(g, axis=1) + sl, 1.0) ** 2)
    reach_r = d[band] + tilt.longest(g, sl) - shortest + 1e-9
    lists = cKDTree(pts).query_ball_point(nodes[band], r=reach_r)
    counts = np.array([len(x) for x in lists])
    which = np.repeat(np.arange(len(band)), counts)
    q = np.concatenate([np.asarray(x, dtype=np.intp) for x in lists])
    v = pts[q] - nodes[band][which]
    dist = np.linalg.norm(v, axis=1)
    e = v / np.maximum(dist, 1e-12)[:, None]
    value = dist - tilt.reach(g[which], sl[which], e) + tilt.radius_m
    f = np.minimum.reduceat(value, np.concatenate([[0], np.cumsum(counts)[:-1]]))
    out = d.copy()
    out[band] = f
    return out
