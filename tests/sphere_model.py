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
