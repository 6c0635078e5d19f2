"""Uniform arc-length resampling of straight plane segments on the surface."""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["DENSE_FRACTION", "Lifter", "resample_segments"]


class Lifter(Protocol):
    """What the resampler needs of a projector (a `planning.surface.SurfaceProjector`)."""

    def lift(self, uv: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        """(Q, 2) plane points -> surface points (Q, 3) and unit normals (Q, 3), world."""
        ...


#: Dense sampling of a pass before arc-length resampling, as a fraction of the point spacing.
DENSE_FRACTION = 0.25


def resample_segments(
    projector: Lifter,
    segments_uv: list[tuple[NDArray, NDArray]],
    spacing: float,
) -> list[tuple[NDArray, NDArray, NDArray]]:
    """Uniform arc-length resampling on the surface of straight plane segments.

    Returns per segment (uv (n, 2), points (n, 3), normals (n, 3)). Two batched projections:
    a dense pass to measure arc length, then the final points.
    """
    dense_t: list[NDArray] = []
    for p0, p1 in segments_uv:
        n = max(2, int(np.ceil(np.linalg.norm(p1 - p0) / (DENSE_FRACTION * spacing))) + 1)
        dense_t.append(np.linspace(0.0, 1.0, n))
    dense_uv = np.concatenate(
        [p0 + t[:, None] * (p1 - p0) for (p0, p1), t in zip(segments_uv, dense_t, strict=True)]
    )
    dense_xyz, _ = projector.lift(dense_uv)
    final_t: list[NDArray] = []
    start = 0
    for (p0, p1), t in zip(segments_uv, dense_t, strict=True):
        xyz = dense_xyz[start : start + len(t)]
        start += len(t)
        if np.linalg.norm(p1 - p0) <= 1e-12:
            final_t.append(np.zeros(1))
            continue
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xyz, axis=0), axis=1))])
        n = max(1, int(np.ceil(arc[-1] / spacing - 1e-9)))
        final_t.append(np.interp(np.linspace(0.0, arc[-1], n + 1), arc, t))
    final_uv = [
        p0 + t[:, None] * (p1 - p0) for (p0, p1), t in zip(segments_uv, final_t, strict=True)
    ]
    xyz, normals = projector.lift(np.concatenate(final_uv))
    out = []
    start = 0
    for uv in final_uv:
        out.append((uv, xyz[start : start + len(uv)], normals[start : start + len(uv)]))
        start += len(uv)
    return out
