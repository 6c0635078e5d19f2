"""Putting planned points onto the surface: a local fit of the region's points, then the model.

Every pass point is first lifted from the best-fit plane onto a local plane fit of the
surface points (moving least squares over the k nearest points in plane coordinates). That
alone is the surface when no model is given. With a model (anything with
``project(points) -> (points, normals)``: a segmentation Model or a SurfaceMesh), the lifted
point — already close to the surface — is projected onto the model, so the closest-point
projection lands on the nearby sheet of the model and not on a far one.

Normals always point to the outward side of the best-fit plane (see `planning.frame`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from planning.errors import PlanningError
from planning.frame import PlaneFrame

#: Neighbours of the local plane fit.
LOCAL_FIT_NEIGHBOURS = 16
#: Query points per chunk of the local fit (bounds its arrays to about 20 MB).
FIT_CHUNK = 50_000


def _first_bad_row(mask: NDArray[np.bool_]) -> int:
    return int(np.flatnonzero(mask)[0])


def check_model(model: Any) -> None:
    """Raise PlanningError unless `model` has a callable ``project``."""
    if not callable(getattr(model, "project", None)):
        raise PlanningError(
            f"model must have a method project(points (N, 3)) -> (points (N, 3), normals (N, 3)) "
            f"(a segmentation Model or a SurfaceMesh); got {type(model).__name__} without one"
        )


def project_with_model(model: Any, points: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Call ``model.project`` and check what it returns: two finite (N, 3) arrays, non-zero
    normals; the normals are returned unit length but not yet oriented."""
    check_model(model)
    name = type(model).__name__
    try:
        result = model.project(points)
    except PlanningError:
        raise
    except Exception as exc:  # the model's own failure, re-raised with the planner's context
        raise PlanningError(
            f"model {name}.project failed on {len(points)} points: {type(exc).__name__}: {exc}"
        ) from exc
    if not isinstance(result, tuple | list) or len(result) != 2:
        raise PlanningError(
            f"model {name}.project must return (points (N, 3), normals (N, 3)); "
            f"got {type(result).__name__}"
        )
    try:
        proj = np.asarray(result[0], dtype=float)
        normals = np.asarray(result[1], dtype=float)
    except (TypeError, ValueError) as exc:
        raise PlanningError(f"model {name}.project returned non-numeric arrays: {exc}") from exc
    n = len(points)
    for what, arr in (("points", proj), ("normals", normals)):
        if arr.shape != (n, 3):
            raise PlanningError(
                f"model {name}.project returned {what} of shape {arr.shape}; expected ({n}, 3) "
                f"for {n} input points"
            )
        bad = ~np.all(np.isfinite(arr), axis=1)
        if bad.any():
            i = _first_bad_row(bad)
            raise PlanningError(
                f"model {name}.project returned non-finite {what} at index {i} "
                f"(input point {points[i].tolist()}): the planner cannot project onto this model "
                f"there"
            )
    norms = np.linalg.norm(normals, axis=1)
    if np.any(norms < 1e-12):
        i = _first_bad_row(norms < 1e-12)
        raise PlanningError(f"model {name}.project returned a zero normal at index {i}")
    return proj, normals / norms[:, None]


class SurfaceProjector:
    """Lifts plane-frame (u, v) points onto the surface of a region.

    Args:
        frame: the region's best-fit plane.
        points: (M, 3) surface points of the region, world frame.
        model: optional surface model with ``project``.
    """

    def __init__(
        self,
        frame: PlaneFrame,
        points: NDArray[np.float64],
        model: Any = None,
        normal_radius_m: float | None = None,
    ):
        if model is not None:
            check_model(model)
        self.frame = frame
        self.model = model
        self.normal_radius_m = normal_radius_m
        uvh = frame.to_plane(points)
        self._uv = uvh[:, :2]
        self._h = uvh[:, 2]
        self._tree = cKDTree(self._uv)
        self._k = int(min(LOCAL_FIT_NEIGHBOURS, len(points)))

    def local_fit(self, uv: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        """Height and plane-frame normal of the local plane fit at (Q, 2) points `uv`.

        Least squares h = a + b du + c dv over the k nearest points; a tiny ridge on (b, c)
        keeps degenerate (collinear) neighbourhoods solvable. Returns (Q,) heights and (Q, 3)
        unit normals in plane coordinates (always with a positive normal component).
        """
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        if len(uv) > FIT_CHUNK:
            # In chunks: the (Q, k, 3) design arrays grow with Q, memory stays bounded.
            parts = [self.local_fit(uv[i : i + FIT_CHUNK]) for i in range(0, len(uv), FIT_CHUNK)]
            return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
        _, idx = self._tree.query(uv, k=self._k)
        idx = np.asarray(idx).reshape(len(uv), self._k)
        d = self._uv[idx] - uv[:, None, :]  # (Q, k, 2)
        design = np.concatenate([np.ones((*d.shape[:2], 1)), d], axis=2)  # (Q, k, 3)
        gram = np.einsum("qki,qkj->qij", design, design)
        scale = np.einsum("qkj,qkj->q", d, d) / self._k + 1e-12
        ridge = np.zeros((len(uv), 3, 3))
        ridge[:, 1, 1] = ridge[:, 2, 2] = 1e-9 * scale
        rhs = np.einsum("qki,qk->qi", design, self._h[idx])
        coef = np.linalg.solve(gram + ridge, rhs[..., None])[..., 0]
        normals = np.stack([-coef[:, 1], -coef[:, 2], np.ones(len(uv))], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        return coef[:, 0], normals

    def footprint_normals(self, uv: NDArray[np.float64]) -> NDArray[np.float64]:
        """(Q, 3) plane-frame unit normals of the plane fitted to the surface points within
        `normal_radius_m` of each (Q, 2) point (the local fit's where fewer than 3 are).

        A flat pad rests on the surface under its whole disc: its axis follows the surface
        averaged over the footprint, not the waves of a reconstruction from a noisy scan
        (a 1 cm-noise HMD surface tilts its own normals by 6 degrees at the median, 20 at the
        rim), which would turn the tool pose by pose."""
        if self.normal_radius_m is None:
            raise PlanningError("footprint_normals needs the projector's normal_radius_m")
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        _, fallback = self.local_fit(uv)
        adj = cKDTree(uv).sparse_distance_matrix(
            self._tree, self.normal_radius_m, output_type="coo_matrix"
        )
        adj = adj.tocsr()
        adj.data[:] = 1.0
        d = self._uv
        cols = np.c_[np.ones(len(d)), d, d[:, 0] ** 2, d[:, 0] * d[:, 1], d[:, 1] ** 2]
        cols = np.c_[cols, self._h, d[:, 0] * self._h, d[:, 1] * self._h]
        m = np.asarray(adj @ cols)  # sums of 1, u, v, uu, uv, vv, h, uh, vh per query
        n, su, sv, suu, suv, svv, sh, suh, svh = m.T
        gram = np.stack(
            [np.stack([n, su, sv], -1), np.stack([su, suu, suv], -1), np.stack([sv, suv, svv], -1)],
            axis=1,
        )
        rhs = np.stack([sh, suh, svh], axis=-1)
        ok = n >= 3
        normals = fallback.copy()
        if ok.any():
            g = gram[ok] + 1e-12 * np.eye(3)[None]
            det = np.linalg.det(g)
            good = np.abs(det) > 1e-18
            coef = np.zeros((int(ok.sum()), 3))
            coef[good] = np.linalg.solve(g[good], rhs[ok][good][..., None])[..., 0]
            fit = np.stack([-coef[:, 1], -coef[:, 2], np.ones(len(coef))], axis=1)
            fit /= np.linalg.norm(fit, axis=1, keepdims=True)
            idx = np.flatnonzero(ok)[good]
            normals[idx] = fit[good]
        return normals

    def lift(self, uv: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        """(Q, 2) plane points -> surface points (Q, 3) and outward unit normals (Q, 3), world."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        if len(uv) == 0:
            return np.zeros((0, 3)), np.zeros((0, 3))
        h, n_plane = self.local_fit(uv)
        points = self.frame.to_world(np.column_stack([uv, h]))
        normals = self.frame.vectors_to_world(n_plane)
        if self.model is None:
            return points, normals
        proj, model_normals = project_with_model(self.model, points)
        if self.normal_radius_m is not None:
            # The pad's axis: the surface averaged over its footprint (footprint_normals).
            return proj, self.frame.vectors_to_world(self.footprint_normals(uv))
        # Orient the model's normals like the local fit (outward), pose by pose.
        flip = np.einsum("ij,ij->i", model_normals, normals) < 0
        model_normals[flip] *= -1.0
        return proj, model_normals
