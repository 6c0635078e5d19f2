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
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from planning.errors import PlanningError

__all__ = ["EDGE_QUANTILE", "EDGE_RADIUS_M", "WALL_CLEARANCE_M", "robust_edge"]

#: The pad keeps this far from the robust edge of a wall (metres): no excluded region, so
#: only the pad's tracking and the edge estimate's error need room.
WALL_CLEARANCE_M = 0.002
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
