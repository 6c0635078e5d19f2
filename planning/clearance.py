"""Where the tool's body would touch what stands proud of the surface: keep-out by the tool stack.

The planner keeps the pad's footprint (radius r, in the region's plane) from keep-out points.
Above the pad the tool goes on: the sander body, the flange F/T sensor (wider than a Ø50 mm
pad) and the arm's last link, all along the tool axis, which follows the surface normal. On a
curved region next to a taller part (the test object's dome between the block and the
freeform part) the tilted stack leans over the neighbour while the pad is still clear of it:
the sander touched the block in every validated run. This module finds the pad positions
where any cylinder of the stack, on the axis along that position's normal, comes within a
margin of a keep-out point, so the planner can keep the tool centre out of them too.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

__all__ = ["BODY_CELLS_PER_RADIUS", "body_blocked"]

#: Grid pitch of the check: the pad radius divided by this.
BODY_CELLS_PER_RADIUS = 8.0


def body_blocked(
    uv: NDArray[np.float64],
    lift: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
    keep_out: NDArray[np.float64],
    cylinders: Sequence[tuple[float, float, float]],
    margin_m: float,
) -> NDArray[np.bool_]:
    """(Q,) True where a pad centred at plane point ``uv`` (Q, 2) would bring the tool stack
    within ``margin_m`` of a ``keep_out`` point (P, 3).

    ``lift`` puts plane points on the surface: (Q, 2) -> (points (Q, 3), outward unit normals
    (Q, 3)). ``cylinders`` are (radius, start, end) along the outward normal from the pad
    face, metres: the stack above the pad (the pad itself is kept out in the plane by the
    planner). A keep-out point at axial height h in [start, end] and radial distance rho from
    the axis blocks when rho <= radius + margin.
    """
    uv = np.atleast_2d(np.asarray(uv, dtype=float))
    blocked = np.zeros(len(uv), dtype=bool)
    ko = np.asarray(keep_out, dtype=float)
    if len(uv) == 0 or len(ko) == 0 or not cylinders:
        return blocked
    p, n = lift(uv)
    tree = cKDTree(ko)
    for radius, start, end in cylinders:
        mid = p + 0.5 * (start + end) * n
        reach = float(np.hypot(0.5 * (end - start), radius + margin_m))
        for k, idx in enumerate(tree.query_ball_point(mid, r=reach)):
            if blocked[k] or not idx:
                continue
            d = ko[idx] - p[k]
            h = d @ n[k]
            rho = np.linalg.norm(d - h[:, None] * n[k], axis=1)
            blocked[k] = bool(((h >= start) & (h <= end) & (rho <= radius + margin_m)).any())
    return blocked
