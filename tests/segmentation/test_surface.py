"""SurfaceMesh: construction checks, geometry, open3d round trip, closest-point projection."""

from __future__ import annotations

import numpy as np
import pytest
from grid_meshes import grid_arrays

from segmentation.errors import SegmentationError
from segmentation.surface import SurfaceMesh


def _closest_on_triangle(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Exact closest point on triangle abc (Ericson, Real-Time Collision Detection, 5.1.5)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = ab @ ap, ac @ ap
    if d1 <= 0 and d2 <= 0:
        return a
    bp = p - b
    d3, d4 = ab @ bp, ac @ bp
    if d3 >= 0 and d4 <= d3:
        return b
    vc = d1 * d4 - d3 * d2
    if vc <= 0 and d1 >= 0 and d3 <= 0:
        return a + d1 / (d1 - d3) * ab
    cp = p - c
    d5, d6 = ab @ cp, ac @ cp
    if d6 >= 0 and d5 <= d6:
        return c
    vb = d5 * d2 - d1 * d6
    if vb <= 0 and d2 >= 0 and d6 <= 0:
        return a + d2 / (d2 - d6) * ac
    va = d3 * d6 - d5 * d4
    if va <= 0 and (d4 - d3) >= 0 and (d5 - d6) >= 0:
        return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b)
    denom = 1.0 / (va + vb + vc)
    return a + ab * (vb * denom) + ac * (vc * denom)


def _bumpy_mesh(n: int = 6) -> SurfaceMesh:
    """A small curved height-field mesh z = 0.1 sin(2x) cos(3y) over [0, 1]²."""
    V, T = grid_arrays(n, height=lambda x, y: 0.1 * np.sin(2 * x) * np.cos(3 * y))
    return SurfaceMesh.from_arrays(V, T)


def _unit_square() -> SurfaceMesh:
    V = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    return SurfaceMesh.from_arrays(V, [[0, 1, 2], [0, 2, 3]])


def test_area_and_normals_of_a_unit_square_follow_the_winding() -> None:
    mesh = _unit_square()
    assert mesh.area_m2 == pytest.approx(1.0)
    np.testing.assert_allclose(mesh.triangle_normals, [[0, 0, 1], [0, 0, 1]])
    np.testing.assert_allclose(mesh.vertex_normals, np.tile([0.0, 0, 1], (4, 1)))
    flipped = SurfaceMesh.from_arrays(mesh.vertices, mesh.triangles[:, ::-1])
    np.testing.assert_allclose(flipped.triangle_normals, [[0, 0, -1], [0, 0, -1]])


def test_arrays_are_copied_and_read_only() -> None:
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    mesh = SurfaceMesh.from_arrays(V, [[0, 1, 2]])
    V[0, 0] = 5.0
    assert mesh.vertices[0, 0] == 0.0
    with pytest.raises(ValueError):
        mesh.vertices[0, 0] = 1.0


def test_open3d_round_trip_keeps_vertices_triangles_and_normals() -> None:
    mesh = _bumpy_mesh()
    back = SurfaceMesh.from_open3d(mesh.to_open3d())
    np.testing.assert_allclose(back.vertices, mesh.vertices)
    np.testing.assert_array_equal(back.triangles, mesh.triangles)
    np.testing.assert_allclose(back.vertex_normals, mesh.vertex_normals)
    assert back.area_m2 == pytest.approx(mesh.area_m2)


def test_project_matches_brute_force_closest_points() -> None:
    mesh = _bumpy_mesh()
    rng = np.random.default_rng(3)
    queries = rng.uniform([-0.2, -0.2, -0.3], [1.2, 1.2, 0.3], size=(150, 3))
    closest, normals = mesh.project(queries)
    tri = mesh.vertices[mesh.triangles]
    for q, got in zip(queries, closest):
        candidates = np.array([_closest_on_triangle(q, *t) for t in tri])
        best = np.min(np.linalg.norm(candidates - q, axis=1))
        assert np.linalg.norm(got - q) == pytest.approx(best, abs=2e-6)
        assert np.min(np.linalg.norm(candidates - got, axis=1)) < 2e-6  # lies on the mesh
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
    np.testing.assert_allclose(mesh.distance(queries), np.linalg.norm(closest - queries, axis=1))


def test_project_interpolates_vertex_normals_barycentrically() -> None:
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    N = np.array([[1.0, 0, 1], [0, 0, 1], [0, 0, 1]]) / np.array([[np.sqrt(2)], [1], [1]])
    mesh = SurfaceMesh(V, np.array([[0, 1, 2]]), N)
    point, normal = mesh.project([[0.25, 0.25, 0.4]])
    np.testing.assert_allclose(point, [[0.25, 0.25, 0.0]], atol=1e-7)
    expected = 0.5 * N[0] + 0.25 * N[1] + 0.25 * N[2]
    np.testing.assert_allclose(normal[0], expected / np.linalg.norm(expected), atol=1e-6)


def test_project_is_precise_far_from_the_world_origin() -> None:
    far = _unit_square().vertices + np.array([1000.0, -2000.0, 50.0])
    mesh = SurfaceMesh.from_arrays(far, [[0, 1, 2], [0, 2, 3]])
    point, _ = mesh.project([[1000.3, -1999.6, 50.2]])
    np.testing.assert_allclose(point, [[1000.3, -1999.6, 50.0]], atol=1e-6)


def test_project_of_no_points_is_empty() -> None:
    point, normal = _unit_square().project(np.zeros((0, 3)))
    assert point.shape == (0, 3) and normal.shape == (0, 3)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"vertices": np.zeros((3, 2))}, r"mesh vertices must have shape \(N, 3\); got \(3, 2\)"),
        (
            {"vertices": [[0, 0, 0], [1, 0, np.nan], [0, 1, 0]]},
            r"mesh vertices must be finite; got 1 non-finite value \(first at row 1\)",
        ),
        ({"triangles": np.zeros((0, 3), dtype=int)}, r"T >= 1; got \(0, 3\)"),
        ({"triangles": [[0, 1, 3]]}, r"index vertices 0..2; got indices in \[0, 3\]"),
        ({"triangles": [[0.0, 1.5, 2.0]]}, "integer vertex indices"),
        ({"vertex_normals": np.zeros((2, 3))}, r"vertex_normals must have the shape of vertices"),
        (
            {"vertex_normals": np.full((3, 3), np.inf)},
            r"^vertex_normals must be finite; got 9 non-finite values \(first at row 0\)$",
        ),
    ],
)
def test_bad_mesh_arrays_are_rejected(kwargs: dict, message: str) -> None:
    args = {
        "vertices": np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]),
        "triangles": np.array([[0, 1, 2]]),
        "vertex_normals": np.tile([0.0, 0, 1], (3, 1)),
    }
    args.update(kwargs)
    with pytest.raises(SegmentationError, match=message):
        SurfaceMesh(**args)


def test_bad_query_points_are_rejected() -> None:
    mesh = _unit_square()
    with pytest.raises(SegmentationError, match=r"points must have shape \(N, 3\); got \(4, 2\)"):
        mesh.project(np.zeros((4, 2)))
    with pytest.raises(
        SegmentationError, match=r"points must be finite; got 1 non-finite value \(first at row 0\)"
    ):
        mesh.distance([[np.nan, 0.0, 0.0]])


def test_a_queried_mesh_pickles_and_projects_the_same_afterwards() -> None:
    import copy
    import pickle

    mesh = _bumpy_mesh()
    query = np.array([[0.3, 0.4, 0.5], [1.5, 0.2, -0.1]])
    before = mesh.project(query)  # builds the open3d scene, which cannot be pickled
    for clone in (pickle.loads(pickle.dumps(mesh)), copy.deepcopy(mesh)):
        np.testing.assert_array_equal(clone.triangles, mesh.triangles)
        after = clone.project(query)
        np.testing.assert_allclose(after[0], before[0])
        np.testing.assert_allclose(after[1], before[1])
        assert not clone.vertices.flags.writeable


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_projection_commutes_with_rigid_motions(seed: int) -> None:
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    R = Rotation.random(random_state=seed).as_matrix()
    t = rng.uniform(-2, 2, 3)
    mesh = _bumpy_mesh()
    moved = SurfaceMesh.from_arrays(mesh.vertices @ R.T + t, mesh.triangles)
    queries = rng.uniform([0, 0, -0.2], [1, 1, 0.2], size=(200, 3))
    points, normals = mesh.project(queries)
    moved_points, moved_normals = moved.project(queries @ R.T + t)
    np.testing.assert_allclose(moved_points, points @ R.T + t, atol=1e-5)
    # Interpolated vertex normals are continuous across edges, so ties between triangles
    # that are equally close cannot change them.
    np.testing.assert_allclose(moved_normals, normals @ R.T, atol=1e-5)
