"""Air-tap picking: the cloud point a ray from the head points at, within an angular radius."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["RayPick", "pick_on_ray"]


@dataclass(frozen=True)
class RayPick:
    """Result of :func:`pick_on_ray`: the chosen point's index (None: no point in the cone),
    its angle off the ray and depth along it, and the smallest angle of any point in front."""

    index: int | None
    angle_deg: float
    depth_m: float
    nearest_angle_deg: float


def pick_on_ray(
    points: ArrayLike,
    origin: ArrayLike,
    direction: ArrayLike,
    *,
    radius_deg: float,
    depth_tolerance_m: float = 0.02,
) -> RayPick:
    """The point of ``points`` (N, 3) the ray (``origin``, unit ``direction``) picks.

    Candidates are the points in front of the origin within ``radius_deg`` of the ray. Of
    those, only the front surface counts (depth along the ray at most ``depth_tolerance_m``
    beyond the nearest candidate's), so a tap picks what the wearer sees, not a point behind
    it that happens to lie closer to the ray; among them the point with the smallest angle
    off the ray wins (ties: the nearer one).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    o = np.asarray(origin, dtype=float)
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    rel = p - o
    depth = rel @ d
    dist = np.linalg.norm(rel, axis=1)
    front = depth > 1e-9
    if not front.any():
        return RayPick(None, math.nan, math.nan, math.nan)
    cosang = np.clip(depth[front] / np.maximum(dist[front], 1e-12), -1.0, 1.0)
    ang = np.degrees(np.arccos(cosang))
    idx = np.flatnonzero(front)
    nearest = float(ang.min())
    inside = ang <= radius_deg
    if not inside.any():
        return RayPick(None, math.nan, math.nan, nearest)
    cand, cang, cdep = idx[inside], ang[inside], depth[idx[inside]]
    surface = cdep <= cdep.min() + depth_tolerance_m
    cand, cang, cdep = cand[surface], cang[surface], cdep[surface]
    best = int(np.lexsort((cdep, cang))[0])
    return RayPick(int(cand[best]), float(cang[best]), float(cdep[best]), nearest)
