"""clean_surface: meshes made to have each artefact (island, sliver, pinch, fin, duplicate)."""

from __future__ import annotations

import numpy as np
import pytest
from grid_meshes import grid_arrays

from segmentation import SegmentationError, SurfaceMesh, boundary_contours, clean_surface


def grid(n: int, size: float, origin=(0.0, 0.0), drop=frozenset()):
    """(V, T) of a square grid of n x n cells in z = 0, counter-clockwise about +z."""
    return grid_arrays(n, size, origin=origin, drop=drop)


def join(*meshes):
    """Concatenate (V, T) pairs into one SurfaceMesh."""
    vs, ts, off = [], [], 0
    for v, t in meshes:
        vs.append(v)
        ts.append(t + off)
        off += len(v)
    return SurfaceMesh.from_arrays(np.concatenate(vs), np.concatenate(ts))


def test_a_clean_mesh_is_unchanged():
    mesh = join(grid(4, 0.4))
    out = clean_surface(mesh)
    assert out.dropped_pieces == () and out.n_pieces == 1
    assert (out.degenerate_triangles, out.non_manifold_triangles, out.split_vertices) == (0, 0, 0)
    np.testing.assert_array_equal(out.mesh.triangles, mesh.triangles)
    np.testing.assert_allclose(out.mesh.vertices, mesh.vertices)


def test_an_island_below_the_area_is_dropped_and_reported_with_its_area():
    main = grid(4, 0.4)  # 0.16 m²
    island = grid(1, 0.005, origin=(1.0, 1.0))  # 25 mm² = 0.25 cm²
    out = clean_surface(join(main, island), min_piece_area_m2=1e-4)
    (piece,) = out.dropped_pieces
    assert piece.area_m2 == pytest.approx(0.005**2)
    assert piece.centroid == pytest.approx((1.0025, 1.0025, 0.0))
    assert piece.n_triangles == 2 and "1 cm²" in piece.reason
    assert out.mesh.area_m2 == pytest.approx(0.16)
    assert out.n_pieces == 1
    # A second patch above the area is kept: two pieces.
    two = clean_surface(join(main, grid(2, 0.2, origin=(1.0, 1.0))))
    assert two.n_pieces == 2 and two.dropped_pieces == ()
    assert two.mesh.area_m2 == pytest.approx(0.16 + 0.04)


def test_degenerate_and_duplicated_triangles_are_dropped():
    v, t = grid(2, 0.2)
    # A sliver: a triangle on three collinear vertices (zero area), a repeated index, a copy.
    v = np.vstack([v, [[0.3, 0.0, 0.0], [0.4, 0.0, 0.0], [0.5, 0.0, 0.0]]])
    t = np.vstack([t, [[9, 10, 11], [0, 0, 1], t[0]]])
    out = clean_surface(SurfaceMesh.from_arrays(v, t))
    assert out.degenerate_triangles == 3
    assert len(out.mesh.triangles) == 8
    assert len(out.mesh.vertices) == 9  # the sliver's vertices are gone with it
    assert len(boundary_contours(out.mesh)) == 1


def test_a_pinched_vertex_is_split_so_both_squares_get_their_own_loop():
    # Two squares touching at one corner vertex (a bow-tie of triangles).
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 1, 0], [2, 2, 0], [1, 2, 0]])
    t = np.array([[0, 1, 2], [0, 2, 3], [2, 4, 5], [2, 5, 6]])
    out = clean_surface(SurfaceMesh.from_arrays(v * 0.1, t))
    assert out.split_vertices == 1
    assert len(out.mesh.vertices) == 8 and out.n_pieces == 2
    loops = boundary_contours(out.mesh)
    assert len(loops) == 2 and not any(loop.is_hole for loop in loops)
    assert sorted(loop.area_m2 for loop in loops) == pytest.approx([0.01, 0.01])
    assert {len(loop.points) for loop in loops} == {4}


def test_a_fin_on_an_edge_is_removed_so_every_edge_has_two_triangles_at_most():
    v, t = grid(2, 0.2)
    # A small fin standing up on the interior edge (vertex 4 = centre, vertex 1 = (0, 0.1)).
    v = np.vstack([v, [[0.0, 0.1, 0.01]]])
    edge = (1, 4)
    t = np.vstack([t, [[edge[0], edge[1], 9]]])
    out = clean_surface(SurfaceMesh.from_arrays(v, t))
    assert out.non_manifold_triangles == 1
    assert out.mesh.area_m2 == pytest.approx(0.04)
    tri = out.mesh.triangles
    edges = np.sort(np.vstack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    assert np.unique(edges, axis=0, return_counts=True)[1].max() == 2


def test_bad_input_and_nothing_left_raise():
    with pytest.raises(SegmentationError, match="needs a SurfaceMesh"):
        clean_surface(np.zeros((3, 3)))  # type: ignore[arg-type]
    with pytest.raises(SegmentationError, match="min_piece_area_m2 must be a finite number"):
        clean_surface(join(grid(1, 0.1)), min_piece_area_m2=-1.0)
    with pytest.raises(
        SegmentationError,
        match=r"largest piece has 100 cm², below the smallest piece kept \(200 cm²\)",
    ):
        clean_surface(join(grid(1, 0.1)), min_piece_area_m2=0.02)
