"""The surface model: a triangle mesh with vertex normals, and closest-point projection onto it.

`SurfaceMesh` is what the Poisson reconstruction returns, what cropping edits and what the
coverage planner projects tool paths onto; like a primitive's model it offers
``project(points) -> (points, normals)`` and ``distance(points)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from segmentation.errors import SegmentationError
from workpieces import as_points

if TYPE_CHECKING:
    import open3d as o3d

__all__ = ["SurfaceMesh"]


def _unit_rows(vectors: np.ndarray) -> np.ndarray:
    """Rows scaled to unit length; zero rows stay zero."""
    norms = np.linalg.norm(vectors, axis=1, keepdims=True)
    return np.divide(vectors, norms, out=np.zeros_like(vectors), where=norms > 0.0)


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, copy=True)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class SurfaceMesh:
    """A triangle surface in the world frame, metres.

    Triangles are wound counter-clockwise seen from the side the normals point to (the outside
    of the workpiece), so boundary loops and triangle normals agree with `vertex_normals`.
    The arrays are copied on construction and made read-only.
    """

    vertices: np.ndarray
    """(V, 3) float64 vertex positions, metres, world frame."""
    triangles: np.ndarray
    """(T, 3) int64 vertex indices per triangle, T >= 1."""
    vertex_normals: np.ndarray
    """(V, 3) float64 unit vertex normals pointing out of the workpiece."""

    def __post_init__(self) -> None:
        vertices = as_points(self.vertices, "mesh vertices", error=SegmentationError)
        tri = np.asarray(self.triangles)
        if tri.ndim != 2 or tri.shape[1] != 3 or tri.shape[0] == 0:
            raise SegmentationError(
                f"mesh triangles must have shape (T, 3) with T >= 1; got {tri.shape}"
            )
        if not np.issubdtype(tri.dtype, np.integer):
            if not np.all(np.isfinite(tri)) or not np.all(tri == np.round(tri)):
                raise SegmentationError(
                    f"mesh triangles must hold integer vertex indices; got dtype {tri.dtype}"
                )
        tri = tri.astype(np.int64)
        if tri.min() < 0 or tri.max() >= len(vertices):
            raise SegmentationError(
                f"mesh triangles index vertices 0..{len(vertices) - 1}; "
                f"got indices in [{tri.min()}, {tri.max()}]"
            )
        normals = as_points(self.vertex_normals, "vertex_normals", error=SegmentationError)
        if normals.shape != vertices.shape:
            raise SegmentationError(
                f"vertex_normals must have the shape of vertices {vertices.shape}; "
                f"got {normals.shape}"
            )
        object.__setattr__(self, "vertices", _readonly(vertices))
        object.__setattr__(self, "triangles", _readonly(tri))
        object.__setattr__(self, "vertex_normals", _readonly(_unit_rows(normals)))

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_arrays(
        cls,
        vertices: npt.ArrayLike,
        triangles: npt.ArrayLike,
        vertex_normals: npt.ArrayLike | None = None,
    ) -> SurfaceMesh:
        """Build a mesh; without `vertex_normals` they are the area-weighted triangle normals."""
        if vertex_normals is not None:
            return cls(np.asarray(vertices), np.asarray(triangles), np.asarray(vertex_normals))
        v = as_points(vertices, "mesh vertices", error=SegmentationError)
        tri = np.asarray(triangles)
        # Validate indices first (through a provisional mesh) so bad triangles get the message.
        provisional = cls(v, tri, np.zeros_like(v))
        return cls(v, provisional.triangles, provisional._area_weighted_vertex_normals())

    @classmethod
    def from_open3d(cls, mesh: o3d.geometry.TriangleMesh) -> SurfaceMesh:
        """Copy an open3d legacy TriangleMesh; vertex normals are computed when it has none."""
        vertices = np.asarray(mesh.vertices, dtype=float)
        triangles = np.asarray(mesh.triangles, dtype=np.int64)
        if mesh.has_vertex_normals() and len(mesh.vertex_normals) == len(vertices):
            return cls(vertices, triangles, np.asarray(mesh.vertex_normals, dtype=float))
        return cls.from_arrays(vertices, triangles)

    def to_open3d(self) -> o3d.geometry.TriangleMesh:
        """A new open3d legacy TriangleMesh with the same vertices, triangles and normals."""
        import open3d as o3d

        mesh = o3d.geometry.TriangleMesh(
            o3d.utility.Vector3dVector(np.array(self.vertices)),
            o3d.utility.Vector3iVector(np.array(self.triangles, dtype=np.int32)),
        )
        mesh.vertex_normals = o3d.utility.Vector3dVector(np.array(self.vertex_normals))
        return mesh

    # ----------------------------------------------------------------- geometry
    @property
    def triangle_normals(self) -> np.ndarray:
        """(T, 3) unit normals from the winding (right-hand rule); zero for degenerate triangles."""
        return _unit_rows(self._triangle_cross())

    @property
    def triangle_areas(self) -> np.ndarray:
        """(T,) triangle areas in m²."""
        return 0.5 * np.linalg.norm(self._triangle_cross(), axis=1)

    @property
    def area_m2(self) -> float:
        """Total surface area in m²."""
        return float(self.triangle_areas.sum())

    def _triangle_cross(self) -> np.ndarray:
        a, b, c = (self.vertices[self.triangles[:, k]] for k in range(3))
        return np.cross(b - a, c - a)

    def _area_weighted_vertex_normals(self) -> np.ndarray:
        cross = self._triangle_cross()  # length = 2 × area, so the sum is area-weighted
        normals = np.zeros_like(self.vertices)
        for k in range(3):
            np.add.at(normals, self.triangles[:, k], cross)
        return _unit_rows(normals)

    # ----------------------------------------------------------------- queries
    @cached_property
    def _scene(self) -> tuple[Any, np.ndarray]:
        """The open3d ray-casting scene (BVH) over the triangles, built once per mesh.

        Vertices are shifted to their centroid before the float32 conversion open3d needs, so
        precision does not degrade for meshes far from the world origin.
        """
        import open3d as o3d

        origin = self.vertices.mean(axis=0)
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(
            o3d.core.Tensor.from_numpy((self.vertices - origin).astype(np.float32)),
            o3d.core.Tensor.from_numpy(self.triangles.astype(np.uint32)),
        )
        return scene, origin

    def closest_triangles(self, points: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """For each point, the index of the closest triangle (N,) and barycentric weights (N, 3).

        The closest point is ``Σ_k w_k · vertices[triangles[i, k]]``.
        """
        import open3d as o3d

        query = as_points(points, "points", single=True, error=SegmentationError)
        if len(query) == 0:
            return np.zeros(0, dtype=np.int64), np.zeros((0, 3))
        scene, origin = self._scene
        result = scene.compute_closest_points(
            o3d.core.Tensor.from_numpy((query - origin).astype(np.float32))
        )
        tri_index = result["primitive_ids"].numpy().astype(np.int64)
        uv = result["primitive_uvs"].numpy().astype(float)
        # open3d's convention: point = (1 - u - v) a + u b + v c.
        weights = np.column_stack([1.0 - uv[:, 0] - uv[:, 1], uv[:, 0], uv[:, 1]])
        return tri_index, np.clip(weights, 0.0, 1.0)

    def project(self, points: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Closest points on the mesh (N, 3) and unit surface normals there (N, 3).

        points: (N, 3) metres, world frame. The closest triangle comes from open3d's
        `RaycastingScene.compute_closest_points` (a BVH built once per mesh; fast for 10k
        queries near the surface, slower for queries far from it, whose search spans more of
        the tree). The point is
        re-evaluated in float64 from the triangle's vertices and the barycentric weights; the
        normal is the barycentric interpolation of the vertex normals (smooth across edges, so
        tool orientations do not jump between facets), falling back to the triangle's own
        normal where the interpolated normals cancel.
        """
        tri_index, weights = self.closest_triangles(points)
        if len(tri_index) == 0:
            return np.zeros((0, 3)), np.zeros((0, 3))
        corners = self.triangles[tri_index]  # (N, 3)
        closest = np.einsum("nk,nkd->nd", weights, self.vertices[corners])
        normals = np.einsum("nk,nkd->nd", weights, self.vertex_normals[corners])
        lengths = np.linalg.norm(normals, axis=1)
        weak = lengths < 1e-9
        if np.any(weak):
            normals[weak] = self.triangle_normals[tri_index[weak]]
        return closest, _unit_rows(normals)

    def distance(self, points: npt.ArrayLike) -> np.ndarray:
        """(N,) unsigned distance in metres from each point to the closest point on the mesh."""
        query = as_points(points, "points", single=True, error=SegmentationError)
        closest, _ = self.project(query)
        return np.linalg.norm(query - closest, axis=1)

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the arrays only; the open3d scene is rebuilt on the next query."""
        return {k: v for k, v in self.__dict__.items() if k != "_scene"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        for value in state.values():
            if isinstance(value, np.ndarray):
                value.flags.writeable = False
        self.__dict__.update(state)

    def __repr__(self) -> str:
        return (
            f"SurfaceMesh(vertices={len(self.vertices)}, triangles={len(self.triangles)}, "
            f"area_m2={self.area_m2:.4g})"
        )
