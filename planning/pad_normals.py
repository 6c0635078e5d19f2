"""The pad's normal at a pose: the plane the flat pad rests on, fitted over its footprint.

A flat pad of radius r pressed on a surface settles on the surface under its whole disc, not on
the tangent plane at its centre. The normal of a reconstructed mesh (Poisson on a noisy scan)
at a single point swings by several degrees from one pose to the next even on a plane (3-4°
per 5 mm step on the test object's slope), and a tool axis following it makes the arm's wrist
and elbow rock, so the joints cannot keep the feed. The normal of the least-squares plane of
the surface points within r of the pose is what the pad itself would take: constant on a plane,
the sphere's normal at the centre of a cap (the disc is symmetric about it), and it averages
the noise over the footprint instead of sampling it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

__all__ = ["MIN_FOOTPRINT_POINTS", "footprint_normals"]

#: Fewer surface points than this under a footprint keep the given normal (no plane to fit).
MIN_FOOTPRINT_POINTS = 6


def footprint_normals(
    positions: NDArray[np.float64],
    normals: NDArray[np.float64],
    tree: cKDTree,
    radius_m: float,
) -> NDArray[np.float64]:
    """Unit normals (K, 3) of the plane fitted to the points of ``tree`` within ``radius_m``
    of each of ``positions`` (K, 3), oriented like ``normals`` (K, 3).

    The plane is the total-least-squares fit (smallest principal axis of the neighbours'
    covariance). A pose with fewer than `MIN_FOOTPRINT_POINTS` points under its footprint
    keeps its normal.
    """
    p = np.asarray(positions, dtype=float)
    n = np.asarray(normals, dtype=float)
    out = n.copy()
    if len(p) == 0:
        return out
    data = np.asarray(tree.data, dtype=float)
    groups = tree.query_ball_point(p, r=radius_m)
    for k, idx in enumerate(groups):
        if len(idx) < MIN_FOOTPRINT_POINTS:
            continue
        q = data[idx]
        d = q - q.mean(axis=0)
        _, vecs = np.linalg.eigh(d.T @ d)
        m = vecs[:, 0]
        out[k] = m if float(m @ n[k]) >= 0.0 else -m
    return out
