"""A sphere as a surface model for planning tests: `project` gives the nearest surface points
and their outward normals (the closed form the planner's model interface asks for)."""

from __future__ import annotations

import numpy as np


class SphereModel:
    def __init__(self, centre: np.ndarray, radius: float) -> None:
        self.c, self.r = np.asarray(centre, dtype=float), float(radius)

    def project(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = np.asarray(p, dtype=float) - self.c
        n = d / np.linalg.norm(d, axis=1, keepdims=True)
        return self.c + self.r * n, n


#: the detail pad's tool stack as (radius, lowest, highest) cylinders along the axis: the
#: sander body and the F/T sensor (the planning tests' stack on the dome)
DETAIL_STACK = ((0.025, 0.008, 0.088), (0.04, 0.088, 0.123))


def tilted_axes(n: np.ndarray, t: float, k: int = 12) -> np.ndarray:
    """(k + 1, 3) the axis n and k axes tilted by t from it, evenly around it."""
    a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    phi = np.linspace(0.0, 2 * np.pi, k, endpoint=False)
    side = np.cos(phi)[:, None] * a + np.sin(phi)[:, None] * b
    return np.vstack([n, np.cos(t) * n + np.sin(t) * side])


def stack_clearance(
    poses: np.ndarray,
    centre: np.ndarray,
    tilt_rad: float,
    pts: np.ndarray,
    stack: tuple[tuple[float, float, float], ...] = DETAIL_STACK,
) -> float:
    """Smallest gap between the stack's cylinders and ``pts`` over the pad centres ``poses``
    on a sphere (centre ``centre``), on every axis within ``tilt_rad`` of the sphere's
    closed-form normal: independent of planning.clearance."""
    worst = np.inf
    for q in poses:
        n = (q - centre) / np.linalg.norm(q - centre)
        for axis in tilted_axes(n, tilt_rad):
            d = pts - q
            h = d @ axis
            rho = np.linalg.norm(d - h[:, None] * axis, axis=1)
            for r, lo, hi in stack:
                m = (h >= lo) & (h <= hi)
                if m.any():
                    worst = min(worst, float((rho[m] - r).min()))
    return worst
