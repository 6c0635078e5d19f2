"""The planned feed: slower where the surface turns the tool faster than the cell allows.

A pad held along the surface normal turns at v * kappa while it moves at feed v over a surface
that curves by kappa (rad/m; 1/R on a sphere of radius R). On the test object's dome (R = 6 cm)
the requested 0.05 m/s turns the tool at 0.83 rad/s, and its wrist, 0.25 m behind the pad,
sweeps at v (1 + L / R), about five times the pad's speed. A real cell programs such a region
slower: `curvature_feed` plans each segment's feed as min(requested, max_turn_rad_s / kappa)
and says so in the path (`ToolPath.segment_feed_m_s`, `ToolPath.feed_note`). The turn-rate
limit is the caller's (the arm's: `robot.tool_turn_limit_rad_s`); planning knows no arm.

kappa of a segment is the angle between the tool axes a window (default: the pad radius)
apart along the in-contact polyline, over their distance along it: the pad normals are planes
under the footprint, and the window keeps a scan's noise from reading as curvature.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from planning.errors import PlanningError
from planning.toolpath import ToolPath

__all__ = ["curvature_feed", "segment_curvatures"]

#: The window when the path has no tool radius (a hand-made path), metres.
DEFAULT_WINDOW_M = 0.02


#: A turn of the travel direction by more than this between two segments splits a run for
#: the window: across a reversal (a pass doubling back along the room's boundary) the axes a
#: window apart lie side by side and read as flat while the tool turns along each leg.
REVERSAL_RAD = math.pi / 2


def _runs(
    in_contact: NDArray[np.bool_], positions: NDArray[np.float64] | None = None
) -> list[tuple[int, int]]:
    """(first, last) segment index of each run of consecutive segments in contact, split
    where the travel direction turns by more than REVERSAL_RAD (with ``positions``)."""
    on = in_contact[:-1] & in_contact[1:]
    cut = np.zeros(len(on), dtype=bool)  # cut[i]: segment i starts a new run
    if positions is not None and len(on) > 1:
        d = np.diff(positions, axis=0)
        length = np.linalg.norm(d, axis=1)
        both = (length[:-1] > 0) & (length[1:] > 0)
        cos = np.einsum("ij,ij->i", d[:-1], d[1:]) / np.maximum(length[:-1] * length[1:], 1e-300)
        cut[1:] = both & (cos < math.cos(REVERSAL_RAD))
    out: list[tuple[int, int]] = []
    start = -1
    for i, flag in enumerate(on.tolist()):
        if start >= 0 and (not flag or cut[i]):
            out.append((start, i - 1))
            start = -1
        if flag and start < 0:
            start = i
    if start >= 0:
        out.append((start, len(on) - 1))
    return out


def segment_curvatures(
    positions: NDArray[np.float64],
    normals: NDArray[np.float64],
    in_contact: NDArray[np.bool_],
    window_m: float,
) -> NDArray[np.float64]:
    """(K-1,) turn of the tool axis per metre of travel (rad/m) on each in-contact segment
    (0 elsewhere): the angle between the axes at arc length s -/+ window_m / 2 around the
    segment's midpoint s (clamped to its run of contact segments, which a reversal of the
    travel direction ends), over their distance."""
    if not (math.isfinite(window_m) and window_m > 0):
        raise PlanningError(f"window_m must be > 0 m; got {window_m}")
    p = np.asarray(positions, dtype=float)
    n = np.asarray(normals, dtype=float)
    ic = np.asarray(in_contact, dtype=bool)
    kappa = np.zeros(max(len(p) - 1, 0))
    for a, b in _runs(ic, p):
        pts, nrm = p[a : b + 2], n[a : b + 2]
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
        if s[-1] <= 0:
            continue
        mid = 0.5 * (s[:-1] + s[1:])
        lo = np.clip(mid - 0.5 * window_m, 0.0, s[-1])
        hi = np.clip(mid + 0.5 * window_m, 0.0, s[-1])
        n_lo = np.stack([np.interp(lo, s, nrm[:, j]) for j in range(3)], axis=1)
        n_hi = np.stack([np.interp(hi, s, nrm[:, j]) for j in range(3)], axis=1)
        n_lo /= np.linalg.norm(n_lo, axis=1, keepdims=True)
        n_hi /= np.linalg.norm(n_hi, axis=1, keepdims=True)
        angle = np.arccos(np.clip(np.einsum("ij,ij->i", n_lo, n_hi), -1.0, 1.0))
        dist = hi - lo
        kappa[a : b + 1] = np.where(dist > 1e-9, angle / np.maximum(dist, 1e-9), 0.0)
    return kappa


def curvature_feed(
    path: ToolPath, *, max_turn_rad_s: float, window_m: float | None = None
) -> ToolPath:
    """``path`` with each in-contact segment's feed min(``path.feed_m_s``, ``max_turn_rad_s``
    / kappa) (`segment_curvatures` over ``window_m``, default the path's tool radius) in
    `ToolPath.segment_feed_m_s`, and a `ToolPath.feed_note` saying where and why the feed is
    lower than requested ("" when it is not). Moves off the surface keep the requested feed."""
    w = float(window_m) if window_m is not None else path.tool_radius_m
    if not math.isfinite(w):
        w = DEFAULT_WINDOW_M
    omega = float(max_turn_rad_s)
    if not (math.isfinite(omega) and omega > 0):
        raise PlanningError(f"max_turn_rad_s must be > 0 rad/s; got {max_turn_rad_s}")
    v = float(path.feed_m_s)
    if len(path) < 2:
        return replace(path, segment_feed_m_s=None, feed_note="")
    kappa = segment_curvatures(path.positions, path.normals, path.in_contact, w)
    with np.errstate(divide="ignore"):
        feeds = np.minimum(v, np.where(kappa > 0, omega / np.where(kappa > 0, kappa, 1.0), v))
    slow = feeds < v * (1 - 1e-9)
    if not slow.any():
        return replace(path, segment_feed_m_s=None, feed_note="")
    seg = np.linalg.norm(np.diff(path.positions, axis=0), axis=1)
    on = path.in_contact[:-1] & path.in_contact[1:]
    share = float(seg[slow].sum() / max(seg[on].sum(), 1e-12))
    i = int(np.argmin(feeds))
    note = (
        f"feed {feeds[i]:.3f} m/s (mean {seg[on].sum() / (seg[on] / feeds[on]).sum():.3f} m/s "
        f"in contact) on {share:.0%} of the contact length: the surface curves with radius "
        f"down to {100.0 / kappa[i]:.1f} cm and turns the tool at v/R, which the cell allows up "
        f"to {omega:.2f} rad/s; requested {v:g} m/s"
    )
    return replace(path, segment_feed_m_s=feeds, feed_note=note)
