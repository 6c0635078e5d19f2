"""boundary_loops: ordered, oriented closed loops; outer first; pieces; touching loops."""

from __future__ import annotations

import numpy as np
import pytest
from grid_meshes import grid_arrays
from scipy.spatial import Delaunay
from scipy.spatial.transform import Rotation

from segmentation.errors import SegmentationError
from segmentation.surface import SurfaceMesh
from segmentation.surface_boundary import boundary_contours, boundary_loops


def grid(n: int, size: float = 1.0, drop: frozenset = frozenset(), flip: bool = False):
    """Square grid in z = 0 without the cells in `drop`; vertex i (n+1) + j at (i, j) size/n."""
    V, T = grid_arrays(n, size, drop=drop)
    return SurfaceMesh.from_arrays(V, T[:, ::-1] if flip else T)


def _vector_area(loop: np.ndarray) -> np.ndarray:
    return 0.5 * np.cross(loop, np.roll(loop, -1, axis=0)).sum(axis=0)


def _perimeter(loop: np.ndarray) -> float:
    return float(np.linalg.norm(loop - np.roll(loop, -1, axis=0), axis=1).sum())


def test_unit_square_boundary_is_its_4_m_perimeter_in_order() -> None:
    (loop,) = boundary_loops(grid(4))
    assert loop.shape == (16, 3)
    steps = np.linalg.norm(np.roll(loop, -1, axis=0) - loop, axis=1)
    np.testing.assert_allclose(steps, 0.25)  # consecutive rim vertices, none skipped
    assert _perimeter(loop) == pytest.approx(4.0)
    # Starts at the smallest vertex index (0, 0) and runs counter-clockwise about +z.
    np.testing.assert_allclose(loop[:2], [[0, 0, 0], [0.25, 0, 0]])
    np.testing.assert_allclose(_vector_area(loop), [0, 0, 1.0], atol=1e-12)
    on_rim = (np.isclose(loop[:, 0], 0) | np.isclose(loop[:, 0], 1)) | (
        np.isclose(loop[:, 1], 0) | np.isclose(loop[:, 1], 1)
    )
    assert on_rim.all()


def test_loops_run_counter_clockwise_about_the_normal_whichever_way_it_points() -> None:
    (loop,) = boundary_loops(grid(4, flip=True))  # normals -z
    np.testing.assert_allclose(_vector_area(loop), [0, 0, -1.0], atol=1e-12)
    np.testing.assert_allclose(loop[1], [0, 0.25, 0])


def test_a_hole_comes_after_the_outer_loop_and_runs_clockwise() -> None:
    outer, hole = boundary_contours(grid(3, drop=frozenset({(1, 1)})))
    assert (outer.is_hole, hole.is_hole) == (False, True)
    assert (outer.length_m, hole.length_m) == pytest.approx((4.0, 4 / 3))
    assert (outer.area_m2, hole.area_m2) == pytest.approx((1.0, 1 / 9))
    assert _vector_area(outer.points)[2] > 0 > _vector_area(hole.points)[2]
    assert hole.vertex_indices.tolist() == [5, 6, 10, 9]  # (1,1) (1,2) (2,2) (2,1): clockwise


def test_a_hole_touching_the_rim_at_one_vertex_is_a_separate_loop() -> None:
    """Cells (0, 0) and (1, 1) removed: the hole and the notched rim share vertex 5."""
    outer, hole = boundary_contours(grid(3, drop=frozenset({(0, 0), (1, 1)})))
    assert (outer.is_hole, hole.is_hole) == (False, True)
    assert outer.length_m == pytest.approx(4.0)
    assert outer.area_m2 == pytest.approx(8 / 9)
    assert hole.length_m == pytest.approx(4 / 3)
    assert 5 in outer.vertex_indices and 5 in hole.vertex_indices
    for loop in (outer, hole):  # simple loops: no vertex twice
        assert len(set(loop.vertex_indices.tolist())) == len(loop.vertex_indices)


def test_two_pieces_touching_at_a_corner_give_two_outer_loops() -> None:
    contours = boundary_contours(grid(2, drop=frozenset({(0, 1), (1, 0)})))
    assert [c.component for c in contours] == [0, 1]
    assert not any(c.is_hole for c in contours)
    assert [c.length_m for c in contours] == pytest.approx([2.0, 2.0])
    assert contours[0].vertex_indices.tolist() == [0, 3, 4, 1]
    assert contours[1].vertex_indices.tolist() == [4, 7, 8, 5]


def test_pieces_are_ordered_by_area_each_with_its_holes() -> None:
    big = grid(3, size=1.0, drop=frozenset({(1, 1)}))
    small = grid(1, size=0.2)
    V = np.vstack([small.vertices + np.array([2.0, 0.0, 0.0]), big.vertices])
    T = np.vstack([small.triangles, big.triangles + len(small.vertices)])
    contours = boundary_contours(SurfaceMesh.from_arrays(V, T))
    assert [(c.component, c.is_hole) for c in contours] == [(0, False), (0, True), (1, False)]
    assert [c.length_m for c in contours] == pytest.approx([4.0, 4 / 3, 0.8])


def test_a_disc_boundary_is_its_circumference() -> None:
    radius, m = 0.3, 96
    rings = [np.zeros((1, 2))]
    for k in range(1, 9):
        r = radius * k / 8
        phi = np.linspace(0, 2 * np.pi, max(6, m * k // 8), endpoint=False) + 0.1 * k
        rings.append(np.c_[r * np.cos(phi), r * np.sin(phi)])
    xy = np.vstack(rings)
    tri = Delaunay(xy).simplices
    a, b, c = (xy[tri[:, k]] for k in range(3))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    tri[cross < 0] = tri[cross < 0][:, ::-1]  # counter-clockwise about +z
    (loop,) = boundary_loops(SurfaceMesh.from_arrays(np.c_[xy, np.zeros(len(xy))], tri))
    assert len(loop) == m
    np.testing.assert_allclose(np.linalg.norm(loop[:, :2], axis=1), radius)
    assert _perimeter(loop) == pytest.approx(2 * m * radius * np.sin(np.pi / m))  # inscribed m-gon
    assert _perimeter(loop) == pytest.approx(2 * np.pi * radius, rel=1e-3)
    assert _vector_area(loop)[2] > 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_loops_do_not_depend_on_a_rigid_motion(seed: int) -> None:
    mesh = grid(4, drop=frozenset({(1, 2), (3, 3)}))
    rotation = Rotation.random(random_state=seed).as_matrix()
    moved = SurfaceMesh.from_arrays(mesh.vertices @ rotation.T + [0.3, -1.0, 2.0], mesh.triangles)
    before, after = boundary_contours(mesh), boundary_contours(moved)
    assert [c.vertex_indices.tolist() for c in before] == [c.vertex_indices.tolist() for c in after]
    assert [c.length_m for c in before] == pytest.approx([c.length_m for c in after])


def test_a_closed_mesh_has_no_boundary() -> None:
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    T = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    with pytest.raises(SegmentationError, match="the mesh is closed: none of its 4 triangles"):
        boundary_loops(SurfaceMesh.from_arrays(V, T))


def test_boundary_loops_needs_a_surface_mesh() -> None:
    with pytest.raises(SegmentationError, match="boundary_loops needs a SurfaceMesh; got list"):
        boundary_loops([[0, 1, 2]])  # type: ignore[arg-type]


def test_loops_survive_triangles_wound_the_wrong_way() -> None:
    mesh = grid(4)
    triangles = mesh.triangles.copy()
    triangles[[0, 9]] = triangles[[0, 9]][:, ::-1]  # two rim triangles flipped
    (loop,) = boundary_contours(SurfaceMesh.from_arrays(mesh.vertices, triangles))
    assert loop.length_m == pytest.approx(4.0)
    assert loop.vertex_indices.tolist() == [0, 5, 10, 15, 20, 21, 22, 23, 24, 19, 14, 9, 4, 3, 2, 1]
