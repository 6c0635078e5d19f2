"""The pad's normal at a pose: the plane the flat pad rests on, fitted over its footprint.

A flat pad of radius r pressed on a surface settles on the surface under its whole disc, not on
the tangent plane at its centre. The normal of a reconstructed mesh (Poisson on a noisy scan)
at a single point swings by several degrees from one pose to the next even on a plane (3-4°
per 5 mm step on the test object's slope), and a tool axis following it makes the arm's wrist
and elbow rock, so the joints cannot keep the feed. The normal of the least-squares plane
through the surface under the footprint (a disc of points around the pose, put on the surface)
is what the pad itself would take: the plane's own normal on a plane, the radial direction at
the centre of a disc on a sphere (the disc is symmetric about it), and on a mesh the average
over the footprint instead of one facet's.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["FOOTPRINT_RINGS", "disc_offsets", "footprint_normals"]

#: (fraction of the pad radius, points on the ring) of the footprint's sample disc.
FOOTPRINT_RINGS = ((0.5, 8), (1.0, 16))


def disc_offsets(radius_m: float) -> NDArray[np.float64]:
    """(D, 2) offsets of the footprint samples in the pad's plane: its centre and the rings."""
    out = [np.zeros((1, 2))]
    for frac, n in FOOTPRINT_RINGS:
        a = 2.0 * np.pi * np.arange(n) / n
        out.append(frac * radius_m * np.column_stack([np.cos(a), np.sin(a)]))
    return np.concatenate(out)


def footprint_normals(
    positions: NDArray[np.float64],
    normals: NDArray[np.float64],
    radius_m: float,
    to_surface: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    *,
    iterations: int = 3,
) -> NDArray[np.float64]:
    """Unit normals (K, 3) of the plane through the surface under a footprint of ``radius_m``
    at each of ``positions`` (K, 3), oriented like ``normals`` (K, 3).

    The footprint is a disc of `disc_offsets` in the plane normal to the given normal; its
    points are put on the surface by ``to_surface`` ((Q, 3) -> (Q, 3), e.g. the planner's
    projection), and the normal is the smallest principal axis of their covariance (total
    least squares). The disc is laid in the plane of the given normal, then (``iterations``
    times in all) in the plane fitted last, so a start several degrees off does not bias it.
    """
    p = np.asarray(positions, dtype=float)
    n = np.asarray(normals, dtype=float)
    if len(p) == 0:
        return n.copy()
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    for _ in range(iterations):
        n = _fit(p, n, radius_m, to_surface)
    return n


def _fit(
    p: NDArray[np.float64],
    n: NDArray[np.float64],
    radius_m: float,
    to_surface: Callable[[NDArray[np.float64]], NDArray[np.float64]],
) -> NDArray[np.float64]:
    # an in-plane basis (t1, t2) per pose
    helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(n, t1)
    d = disc_offsets(radius_m)  # (D, 2)
    disc = p[:, None, :] + d[None, :, :1] * t1[:, None, :] + d[None, :, 1:] * t2[:, None, :]
    on = np.asarray(to_surface(disc.reshape(-1, 3)), dtype=float).reshape(disc.shape)
    c = on - on.mean(axis=1, keepdims=True)
    cov = np.einsum("kdi,kdj->kij", c, c)
    _, vecs = np.linalg.eigh(cov)
    m = vecs[:, :, 0]
    flip = np.einsum("ij,ij->i", m, n) < 0.0
    m[flip] *= -1.0
    return m
