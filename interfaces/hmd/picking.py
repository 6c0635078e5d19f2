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
    occlusion_deg: float = 0.5,
    depth_tolerance_m: float = 0.03,
) -> RayPick:
    """The point of ``points`` (N, 3) the ray (``origin``, unit ``direction``) picks: the point
    in front of the origin with the smallest angle off the ray, within ``radius_deg``, that is
    not hidden.

    A point is hidden when another point lies within ``occlusion_deg`` of its direction from
    the origin and more than ``depth_tolerance_m`` nearer (a surface in front of it), so a tap
    picks what the wearer sees, not a point behind a nearer surface that happens to lie
    closer to the ray. Ties go to the nearer point.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    o = np.asarray(origin, dtype=float)
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    rel = p - o
    depth = rel @ d
    dist = np.linalg.norm(rel, axis=1)
    front = np.flatnonzero((depth > 1e-9) & (dist > 1e-9))
    if not len(front):
        return RayPick(None, math.nan, math.nan, math.nan)
    unit = rel[front] / dist[front, None]
    ang = np.degrees(np.arccos(np.clip(unit @ d, -1.0, 1.0)))
    nearest = float(ang.min())
    cand = np.flatnonzero(ang <= radius_deg)
    if not len(cand):
        return RayPick(None, math.nan, math.nan, nearest)
    # possible occluders: front points within the cone widened by the occlusion angle
    occ = np.flatnonzero(ang <= radius_deg + occlusion_deg)
    cos_eps = math.cos(math.radians(occlusion_deg))
    close = (unit[cand] @ unit[occ].T) >= cos_eps  # (C, O) directions within occlusion_deg
    nearer = dist[front][occ][None, :] < dist[front][cand][:, None] - depth_tolerance_m
    visible = ~(close & nearer).any(axis=1)
    cand = cand[visible]
    if not len(cand):  # pragma: no cover - the nearest candidate is never hidden
        return RayPick(None, math.nan, math.nan, nearest)
    best = cand[np.lexsort((dist[front][cand], ang[cand]))[0]]
    return RayPick(int(front[best]), float(ang[best]), float(depth[front][best]), nearest)
