"""The minimum-area bounding rectangle of a 2-D point set, with a canonical long axis.

The raster direction of the coverage path is the long side of this rectangle (paper, section
"Mixed Reality Interface", after Schneyer et al. 2023). The rectangle is found with the
rotating-calipers candidate set: one of its sides is collinear with an edge of the convex hull
(Freeman & Shapira 1975), so each hull edge gives one candidate. Hand-written because shapely's
`minimum_rotated_rectangle` returns only a polygon, not the axes, and its choice among tied or
near-square rectangles is not specified; here the choice is a documented rule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull, QhullError

from planning.errors import PlanningError
from workpieces import as_points

#: Relative tolerance under which two candidate areas count as equal.
AREA_RTOL = 1e-9
#: Relative tolerance for alignment scores and component ties.
TIE_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class Rectangle:
    """An oriented rectangle in the plane.

    Attributes:
        center: (2,) centre.
        axes: (2, 2) unit axes as rows; ``axes[0]`` is the long (raster) axis, ``axes[1]`` is
            ``axes[0]`` turned by +90 degrees, so the frame is right-handed.
        extents: (2,) full side lengths along ``axes[0]`` and ``axes[1]``;
            ``extents[0] >= extents[1]`` unless the rectangle is near-square (then the long
            axis was chosen by the near-square rule and may be the slightly shorter side).
        near_square: whether the sides differ by at most the near-square tolerance.
    """

    center: NDArray[np.float64]
    axes: NDArray[np.float64]
    extents: NDArray[np.float64]
    near_square: bool

    @property
    def area(self) -> float:
        """Area in the units of the input squared."""
        return float(self.extents[0] * self.extents[1])

    def corners(self) -> NDArray[np.float64]:
        """(4, 2) corners, counter-clockwise."""
        half = 0.5 * self.extents
        signs = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
        return self.center + (signs * half) @ self.axes


def canonical_sign(vector: NDArray[np.float64]) -> NDArray[np.float64]:
    """Flip `vector` so that its component of largest magnitude is positive.

    Ties (magnitudes equal within `TIE_TOL`) go to the earlier component (x before y before z),
    so the sign is deterministic for directions at 45 degrees.
    """
    mags = np.abs(vector)
    top = int(np.flatnonzero(mags >= mags.max() * (1.0 - TIE_TOL) - 1e-15)[0])
    return -vector if vector[top] < 0 else vector.copy()


def _perp(axis: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.array([-axis[1], axis[0]])


def _hull_vertices(points: NDArray[np.float64]) -> NDArray[np.float64]:
    try:
        hull = ConvexHull(points)
    except QhullError as exc:
        raise PlanningError(
            f"points_2d span no area (all points coincide or are collinear; got "
            f"{len(points)} points): a bounding rectangle needs at least 3 non-collinear points"
        ) from exc
    return points[hull.vertices]


def _prefer_axis(points: NDArray[np.float64], prefer: ArrayLike | None) -> NDArray[np.float64]:
    """The direction that settles a near-square choice: `prefer`, else the first principal axis
    of the points, else +x when the point spread is isotropic."""
    if prefer is not None:
        p = np.asarray(prefer, dtype=float).reshape(-1)
        if p.shape != (2,) or not np.all(np.isfinite(p)) or np.linalg.norm(p) == 0.0:
            raise PlanningError(
                f"prefer must be a finite non-zero 2-vector; got {np.asarray(prefer).tolist()!r}"
            )
        return p / np.linalg.norm(p)
    cov = np.cov(points.T)
    evals, evecs = np.linalg.eigh(cov)
    if evals[1] <= 0.0 or evals[0] >= 0.99 * evals[1]:
        return np.array([1.0, 0.0])
    return evecs[:, 1]


def min_area_rectangle(
    points_2d: ArrayLike, *, near_square_tol: float = 0.02, prefer: ArrayLike | None = None
) -> Rectangle:
    """The minimum-area rectangle enclosing `points_2d` (N, 2), with a canonical long axis.

    Rule for the long axis: the longer side of the minimum-area rectangle. When the sides
    differ by at most `near_square_tol` (relative to the longer side), or several rectangles
    have the same minimum area, the candidate axis most parallel to `prefer` wins (default: the
    first principal axis of the points, or +x when their spread is isotropic); remaining ties go
    to the axis with the larger |x| component, then the larger y component. The long axis is
    signed so its largest component is positive (`canonical_sign`). The result does not depend
    on the order of the points.
    """
    pts = as_points(points_2d, "points_2d", dim=2, min_rows=3, error=PlanningError)
    if not 0.0 <= near_square_tol < 1.0:
        raise PlanningError(f"near_square_tol must be in [0, 1); got {near_square_tol}")
    prefer_axis = _prefer_axis(pts, prefer)

    # Centre for conditioning: the hull of points far from the origin loses digits otherwise.
    shift = pts.mean(axis=0)
    hull = _hull_vertices(pts - shift)
    edges = np.roll(hull, -1, axis=0) - hull
    lengths = np.linalg.norm(edges, axis=1)
    keep = lengths > 0.0
    dirs = edges[keep] / lengths[keep, None]
    # Fold every edge direction into one half-plane so parallel edges give identical candidates.
    # (canonical_sign, vectorised: largest component positive, ties to the earlier one)
    top = np.argmax(
        np.abs(dirs) >= np.abs(dirs).max(axis=1, keepdims=True) * (1 - TIE_TOL) - 1e-15, axis=1
    )
    dirs = dirs * np.where(dirs[np.arange(len(dirs)), top] < 0, -1.0, 1.0)[:, None]
    perps = np.stack([-dirs[:, 1], dirs[:, 0]], axis=1)
    along = hull @ dirs.T  # (H, C)
    across = hull @ perps.T
    lo_a, hi_a = along.min(axis=0), along.max(axis=0)
    lo_c, hi_c = across.min(axis=0), across.max(axis=0)
    areas = (hi_a - lo_a) * (hi_c - lo_c)
    best = areas.min()
    if best <= 0.0:
        raise PlanningError("points_2d span no area (collinear): no rectangle with a short side")
    tied = np.flatnonzero(areas <= best * (1.0 + AREA_RTOL))

    # Candidate long axes: (axis, its extent, other extent, centre) from every tied rectangle.
    candidates: list[tuple[NDArray[np.float64], float, float, NDArray[np.float64], bool]] = []
    for i in tied:
        ext = np.array([hi_a[i] - lo_a[i], hi_c[i] - lo_c[i]])
        centre = 0.5 * (lo_a[i] + hi_a[i]) * dirs[i] + 0.5 * (lo_c[i] + hi_c[i]) * perps[i]
        square = (ext.max() - ext.min()) <= near_square_tol * ext.max()
        options = [0, 1] if square else [int(np.argmax(ext))]
        for k in options:
            axis = canonical_sign(dirs[i] if k == 0 else perps[i])
            candidates.append((axis, float(ext[k]), float(ext[1 - k]), centre, bool(square)))

    if len(candidates) == 1:
        axis, long_ext, short_ext, centre, square = candidates[0]
    else:
        scores = np.array([abs(float(c[0] @ prefer_axis)) for c in candidates])
        top = scores >= scores.max() - TIE_TOL
        pool = [c for c, t in zip(candidates, top, strict=True) if t]
        # Remaining ties: larger |x|, then larger y (deterministic, order-free).
        pool.sort(key=lambda c: (-round(abs(c[0][0]), 9), -round(c[0][1], 9)))
        axis, long_ext, short_ext, centre, square = pool[0]
    axes = np.stack([axis, _perp(axis)])
    return Rectangle(
        center=centre + shift,
        axes=axes,
        extents=np.array([long_ext, short_ext]),
        near_square=square,
    )
