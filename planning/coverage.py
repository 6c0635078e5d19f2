"""How much of a target the tool touched: the coverage metric of a (planned or executed) path.

A surface sample counts as touched when it lies within the tool footprint of the in-contact
path: its distance to the in-contact polyline (not only to its vertices) is at most the tool
radius. The polyline is resampled densely (every tool_radius / 20) and searched with a KD-tree;
the distance to the densified points overestimates the distance to the polyline by at most
(step/2)^2 / (2 r) = r / 3200 (0.02 mm for the Ø 125 mm pad).
With sample normals, the distance is measured tangentially — in the sample's tangent plane —
and the sample must also lie within `max_depth_m` of the path along its normal, so a pad that
rides a few millimetres above or into a curved surface still counts its full disc.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from planning.errors import PlanningError
from planning.toolpath import ToolPath
from workpieces import as_points

#: Densification step of the path polyline, in tool radii.
DENSIFY_STEP_RADII = 0.05
#: Candidates per sample for the tangential test.
TANGENTIAL_CANDIDATES = 24


@dataclass(frozen=True, eq=False)
class Coverage:
    """Result of `coverage`.

    Attributes:
        target_fraction: touched target samples / target samples, in [0, 1].
        off_target_area_m2: area of the touched samples outside the target, m².
        covered_mask: (N,) bool, which samples the footprint touched.
    """

    target_fraction: float
    off_target_area_m2: float
    covered_mask: NDArray[np.bool_]

    def to_dict(self) -> dict[str, float]:
        """The two figures, for JSON reports."""
        return {
            "target_fraction": self.target_fraction,
            "off_target_area_m2": self.off_target_area_m2,
        }


def _contact_segments(
    path: ToolPath | ArrayLike, in_contact: ArrayLike | None
) -> NDArray[np.float64]:
    if isinstance(path, ToolPath):
        if in_contact is not None:
            raise PlanningError(
                "in_contact is taken from the ToolPath; pass it only with an array path"
            )
        return path.contact_segments()
    pos = as_points(path, "path (a ToolPath or positions)", error=PlanningError)
    flags = np.ones(len(pos), bool) if in_contact is None else np.asarray(in_contact, dtype=bool)
    if flags.shape != (len(pos),):
        raise PlanningError(f"in_contact must have shape ({len(pos)},); got {flags.shape}")
    both = flags[:-1] & flags[1:]
    segs = np.stack([pos[:-1][both], pos[1:][both]], axis=1)
    lone = flags & ~np.r_[False, both] & ~np.r_[both, False]  # isolated contact poses
    if lone.any():
        segs = np.concatenate([segs, np.repeat(pos[lone][:, None, :], 2, axis=1)])
    return segs


def densify(segments: NDArray[np.float64], step: float) -> NDArray[np.float64]:
    """Points every <= `step` along (S, 2, 3) segments, both ends included."""
    if len(segments) == 0:
        return np.zeros((0, 3))
    lengths = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1)
    counts = np.maximum(1, np.ceil(lengths / step).astype(int))
    seg_id = np.repeat(np.arange(len(segments)), counts + 1)
    starts = np.cumsum(np.r_[0, counts[:-1] + 1])
    t = (np.arange(len(seg_id)) - np.repeat(starts, counts + 1)) / np.repeat(counts, counts + 1)
    a, b = segments[seg_id, 0], segments[seg_id, 1]
    return a + t[:, None] * (b - a)


def footprint_touched(
    centres: NDArray[np.float64],
    points: NDArray[np.float64],
    normals: NDArray[np.float64],
    radius: float,
    depth: float,
    candidates: int = TANGENTIAL_CANDIDATES,
) -> NDArray[np.bool_]:
    """(N,) which of ``points`` (unit ``normals``) a footprint centred at one of ``centres``
    touches: tangential distance <= ``radius`` and normal offset <= ``depth``.

    The ``candidates`` nearest centres are tested first; a point whose candidates all fail
    but reach as far as the last may be touched by a farther centre (a nearer pass too deep
    along its normal, on a dome), so every centre within reach is tested for those."""
    out = np.zeros(len(points), dtype=bool)
    if len(centres) == 0 or len(points) == 0:
        return out
    reach = float(np.hypot(radius, depth)) * (1 + 1e-9)
    tree = cKDTree(centres)
    k = int(min(candidates, len(centres)))
    dist, idx = tree.query(points, k=k, distance_upper_bound=reach)
    dist, idx = dist.reshape(len(points), k), idx.reshape(len(points), k)
    ok = np.isfinite(dist)
    offset = centres[np.where(ok, idx, 0)] - points[:, None, :]  # (N, k, 3)
    along_n = np.einsum("nkj,nj->nk", offset, normals)
    tangential = np.sqrt(np.maximum(np.einsum("nkj,nkj->nk", offset, offset) - along_n**2, 0))
    out = np.any(ok & (tangential <= radius) & (np.abs(along_n) <= depth), axis=1)
    for i in np.flatnonzero(~out & ok[:, -1]):
        near = np.asarray(tree.query_ball_point(points[i], reach), dtype=int)
        off = centres[near] - points[i]
        along = off @ normals[i]
        tang = np.sqrt(np.maximum(np.einsum("kj,kj->k", off, off) - along**2, 0))
        out[i] = bool(np.any((tang <= radius) & (np.abs(along) <= depth)))
    return out


def coverage(
    path: ToolPath | ArrayLike,
    sample_points: ArrayLike,
    target_mask: ArrayLike,
    *,
    tool_radius: float,
    area_per_point_m2: float,
    normals: ArrayLike | None = None,
    in_contact: ArrayLike | None = None,
    max_depth_m: float | None = None,
) -> Coverage:
    """Fraction of the target touched by the tool footprint, and the area touched outside it.

    Args:
        path: a ToolPath (its in-contact poses are used), or (K, 3) executed contact positions
            (e.g. from simulation), all in contact unless `in_contact` (K,) says otherwise.
        sample_points: (N, 3) dense, area-uniform samples of the surface, world frame.
        target_mask: (N,) bool, which samples belong to the target.
        tool_radius: pad radius, metres.
        area_per_point_m2: surface area each sample stands for.
        normals: optional (N, 3) sample normals for the tangential distance.
        max_depth_m: with normals, the largest normal offset of a touched sample (default
            tool_radius / 4).
    """
    tool_radius = float(tool_radius)
    if not (np.isfinite(tool_radius) and tool_radius > 0):
        raise PlanningError(f"tool_radius must be a finite number > 0; got {tool_radius}")
    area = float(area_per_point_m2)
    if not (np.isfinite(area) and area > 0):
        raise PlanningError(f"area_per_point_m2 must be a finite number > 0; got {area}")
    pts = as_points(sample_points, "sample_points", error=PlanningError)
    mask = np.asarray(target_mask)
    if mask.shape != (len(pts),) or mask.dtype != bool:
        raise PlanningError(
            f"target_mask must be a bool array of shape ({len(pts)},); got {mask.dtype} {mask.shape}"
        )
    if not mask.any():
        raise PlanningError("target_mask selects no sample: the target fraction is undefined")
    nrm = None
    if normals is not None:
        nrm = as_points(normals, "normals", error=PlanningError)
        if nrm.shape != pts.shape:
            raise PlanningError(f"normals must have shape {pts.shape}; got {nrm.shape}")
        lengths = np.linalg.norm(nrm, axis=1)
        if np.any(lengths < 1e-12):
            raise PlanningError(f"normals has a zero vector at row {int(np.argmin(lengths))}")
        nrm = nrm / lengths[:, None]
    depth = tool_radius / 4.0 if max_depth_m is None else float(max_depth_m)
    if not (np.isfinite(depth) and depth >= 0):
        raise PlanningError(f"max_depth_m must be a finite number >= 0; got {max_depth_m}")

    dense = densify(_contact_segments(path, in_contact), DENSIFY_STEP_RADII * tool_radius)
    covered = np.zeros(len(pts), bool)
    if len(dense):
        if nrm is None:
            tree = cKDTree(dense)
            dist, _ = tree.query(pts, k=1, distance_upper_bound=tool_radius * (1 + 1e-9))
            covered = np.isfinite(dist)
        else:
            covered = footprint_touched(dense, pts, nrm, tool_radius, depth)
    target_fraction = float(np.count_nonzero(covered & mask) / np.count_nonzero(mask))
    off_area = float(np.count_nonzero(covered & ~mask) * area)
    covered.setflags(write=False)
    return Coverage(
        target_fraction=target_fraction, off_target_area_m2=off_area, covered_mask=covered
    )
