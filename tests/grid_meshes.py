"""Triangle grids the surface tests build their meshes from (one definition of the layout)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def grid_arrays(
    n: int,
    size: float = 1.0,
    *,
    origin: tuple[float, float] = (0.0, 0.0),
    drop: frozenset[tuple[int, int]] = frozenset(),
    height: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(V, T) of an n x n-cell square grid: vertex i (n+1) + j at ``origin + (i, j) size / n``,
    z = ``height(x, y)`` (default 0); each cell not in ``drop`` split along its
    (i, j)-(i+1, j+1) diagonal into two triangles wound counter-clockwise about +z."""
    xs = np.linspace(0.0, size, n + 1)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    x, y = X.ravel() + origin[0], Y.ravel() + origin[1]
    V = np.c_[x, y, np.zeros(X.size) if height is None else height(x, y)]
    T = []
    for i in range(n):
        for j in range(n):
            if (i, j) not in drop:
                a, b = i * (n + 1) + j, (i + 1) * (n + 1) + j
                T += [[a, b, b + 1], [a, b + 1, a + 1]]
    return V, np.array(T)
