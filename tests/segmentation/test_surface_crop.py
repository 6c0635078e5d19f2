"""crop: remove marked vertices, a 3D box or a screen rectangle; re-index; bad input."""

from __future__ import annotations

import numpy as np
import pytest
from grid_meshes import grid_arrays

from segmentation.errors import SegmentationError
from segmentation.surface import SurfaceMesh
from segmentation.surface_boundary import boundary_contours
from segmentation.surface_crop import Box3D, PinholeCamera, crop, submesh

N = 10  # cells per side of the unit-square grid; spacing 0.1 m


def grid(n: int = N) -> SurfaceMesh:
    """Unit square in z = 0, (n+1)² vertices (index i (n+1) + j at x = i/n, y = j/n), each
    cell split along its (i, j)-(i+1, j+1) diagonal, wound counter-clockwise about +z."""
    return SurfaceMesh.from_arrays(*grid_arrays(n))


def index(i: int, j: int, n: int = N) -> int:
    return i * (n + 1) + j


def _triangle_set(mesh: SurfaceMesh) -> set[tuple]:
    return {tuple(np.round(mesh.vertices[t], 9).ravel()) for t in mesh.triangles}


# Removing the 5 x 5 vertices 0.3..0.7 takes every triangle touching them: the hole is the
# square ring 0.2..0.8 (perimeter 2.4, area 0.36) with the two corners the cell diagonals cut
# off, each replacing 0.2 m of rim by a 0.1 √2 diagonal and removing a 0.005 m² triangle.
HOLE_PERIMETER = 2.4 - 2 * (0.2 - 0.1 * np.sqrt(2))
HOLE_AREA = 0.36 - 2 * 0.005


def test_removing_one_vertex_removes_its_six_triangles_and_reindexes() -> None:
    mesh = grid()
    centre = index(5, 5)
    out = crop(mesh, vertices=[centre])
    assert len(out.vertices) == len(mesh.vertices) - 1
    assert len(out.triangles) == len(mesh.triangles) - 6
    np.testing.assert_allclose(out.vertices, np.delete(mesh.vertices, centre, axis=0))
    assert out.area_m2 == pytest.approx(1.0 - 6 * 0.005)
    touching = np.any(mesh.triangles == centre, axis=1)
    expected = _triangle_set(SurfaceMesh.from_arrays(mesh.vertices, mesh.triangles[~touching]))
    assert _triangle_set(out) == expected
    outer, hole = boundary_contours(out)
    assert outer.length_m == pytest.approx(4.0)
    assert hole.length_m == pytest.approx(0.4 + 0.2 * np.sqrt(2))


def test_a_boolean_vertex_mask_marks_the_same_as_indices() -> None:
    mesh = grid()
    mask = np.zeros(len(mesh.vertices), dtype=bool)
    mask[[index(2, 3), index(7, 7)]] = True
    by_mask = crop(mesh, vertices=mask)
    by_index = crop(mesh, vertices=np.array([index(7, 7), index(2, 3)]))
    np.testing.assert_array_equal(by_mask.triangles, by_index.triangles)
    np.testing.assert_allclose(by_mask.vertices, by_index.vertices)


def test_an_empty_vertex_list_removes_nothing() -> None:
    mesh = grid()
    out = crop(mesh, vertices=np.array([], dtype=int))
    np.testing.assert_array_equal(out.triangles, mesh.triangles)


def test_a_box_cuts_one_hole_of_the_known_perimeter() -> None:
    mesh = grid()
    out = crop(mesh, box=Box3D(center=[0.5, 0.5, 0.0], half_extents=[0.25, 0.25, 0.1]))
    assert len(out.vertices) == 121 - 25
    assert out.area_m2 == pytest.approx(1.0 - HOLE_AREA)
    outer, hole = boundary_contours(out)
    assert (outer.is_hole, hole.is_hole) == (False, True)
    assert outer.length_m == pytest.approx(4.0)
    assert hole.length_m == pytest.approx(HOLE_PERIMETER)
    assert hole.area_m2 == pytest.approx(HOLE_AREA)


def test_keep_inside_keeps_only_the_box() -> None:
    out = crop(grid(), box=Box3D([0.5, 0.5, 0.0], [0.301, 0.301, 0.1]), keep_inside=True)
    assert len(out.vertices) == 49
    assert out.area_m2 == pytest.approx(0.36)
    (rim,) = boundary_contours(out)
    assert rim.length_m == pytest.approx(2.4)


def test_an_oriented_box_marks_the_vertices_inside_its_rotated_axes() -> None:
    mesh = grid()
    angle = np.deg2rad(30.0)
    c, s = np.cos(angle), np.sin(angle)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    box = Box3D([0.45, 0.55, 0.0], [0.3, 0.12, 0.05], rotation)
    out = crop(mesh, box=box)
    # Independent expectation: coordinates along the box axes (1, tan 30°) and (-tan 30°, 1).
    d = mesh.vertices - [0.45, 0.55, 0.0]
    along_u = d @ np.array([c, s, 0.0])
    along_v = d @ np.array([-s, c, 0.0])
    inside = (np.abs(along_u) <= 0.3) & (np.abs(along_v) <= 0.12) & (np.abs(d[:, 2]) <= 0.05)
    assert 0 < inside.sum() < len(inside)
    touching = np.any(inside[mesh.triangles], axis=1)
    expected = SurfaceMesh.from_arrays(mesh.vertices, mesh.triangles[~touching])
    assert _triangle_set(out) == _triangle_set(expected)


def _camera_above(height: float = 2.0) -> PinholeCamera:
    """Looks straight down at the grid centre: camera x = world x, camera y = world -y."""
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = [0.5, 0.5, height]
    K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
    return PinholeCamera(K, T, 640, 480)


def test_camera_projection_follows_the_pinhole_formula() -> None:
    uv, depth = _camera_above().project([[0.2, 0.3, 0.0], [0.5, 0.5, 3.0]])
    # u = 500 (x - 0.5) / 2 + 320, v = -500 (y - 0.5) / 2 + 240 at depth 2.
    np.testing.assert_allclose(uv[0], [250 * 0.2 + 195, 365 - 250 * 0.3])
    np.testing.assert_allclose(depth, [2.0, -1.0])
    assert np.all(np.isnan(uv[1]))


def test_a_screen_rectangle_cuts_the_same_hole_as_the_matching_box() -> None:
    mesh = grid()
    # x in [0.25, 0.75] -> u in [257.5, 382.5]; y in [0.25, 0.75] -> v in [177.5, 302.5].
    out = crop(mesh, screen_rect=(257.5, 177.5, 382.5, 302.5), camera=_camera_above())
    by_box = crop(mesh, box=Box3D([0.5, 0.5, 0.0], [0.25, 0.25, 0.1]))
    assert _triangle_set(out) == _triangle_set(by_box)
    assert boundary_contours(out)[1].length_m == pytest.approx(HOLE_PERIMETER)


def test_a_screen_rectangle_ignores_vertices_behind_the_camera() -> None:
    mesh = grid()
    looking_up = _camera_above(height=-2.0)
    T = looking_up.T_world_camera.copy()
    T[:3, :3] = np.diag([1.0, 1.0, 1.0])  # z forward = world +z: the grid at z = 0 is behind
    T[:3, 3] = [0.5, 0.5, 0.5]
    camera = PinholeCamera(looking_up.intrinsics, T, 640, 480)
    out = crop(mesh, screen_rect=(0, 0, 640, 480), camera=camera)
    np.testing.assert_array_equal(out.triangles, mesh.triangles)


def test_marks_combine_by_union() -> None:
    mesh = grid()
    box = Box3D([0.5, 0.5, 0.0], [0.25, 0.25, 0.1])
    both = crop(mesh, vertices=[index(0, 0)], box=box)
    assert len(both.vertices) == 121 - 25 - 1
    # The (0, 0) corner lies on its cell's diagonal, so both triangles of that cell go.
    assert both.area_m2 == pytest.approx(1.0 - HOLE_AREA - 0.01)


def test_submesh_keeps_the_selected_triangles() -> None:
    mesh = grid(2)
    out = submesh(mesh, [True, False] * 4)
    assert out.area_m2 == pytest.approx(4 * 0.125)
    np.testing.assert_allclose(out.triangle_normals[:, 2], 1.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({}, "crop needs something to mark: vertices, box or screen_rect"),
        (
            {"vertices": [0, 121]},
            r"vertex indices out of range: \[121\]; the mesh has vertices 0..120",
        ),
        ({"vertices": [-1]}, r"vertex indices out of range: \[-1\]"),
        ({"vertices": [0.5]}, "vertex indices must be integers; got dtype float64"),
        (
            {"vertices": np.ones(5, dtype=bool)},
            r"a boolean vertex mask must have shape \(121,\); got \(5,\)",
        ),
        (
            {"vertices": np.arange(121)},
            "the crop removes everything: none of the 200 triangles is left",
        ),
        ({"box": Box3D([0.5, 0.5, 0], [2.0, 2.0, 2.0])}, "the crop removes everything"),
        ({"box": ([0, 0, 0], [1, 1, 1])}, "box must be a Box3D; got tuple"),
        (
            {"screen_rect": (0, 0, 10, 10)},
            "screen_rect needs the camera that took the image: camera=None",
        ),
        (
            {"screen_rect": (0, 0, 10, 10), "camera": "cam"},
            "camera must be a PinholeCamera; got str",
        ),
        (
            {"screen_rect": (600, 0, 700, 10), "camera": "above"},
            r"lies \(partly\) outside the image; accepted: 0 <= u <= 640, 0 <= v <= 480",
        ),
        ({"screen_rect": (-5, 0, 10, 10), "camera": "above"}, "outside the image"),
        ({"screen_rect": (10, 0, 5, 10), "camera": "above"}, "u_min < u_max and v_min < v_max"),
        (
            {"screen_rect": (0, 0, 10), "camera": "above"},
            r"screen_rect must be 4 finite numbers \(u_min, v_min, u_max, v_max\)",
        ),
        (
            {"screen_rect": (0, 0, np.nan, 10), "camera": "above"},
            "screen_rect must be 4 finite numbers",
        ),
    ],
)
def test_bad_crop_input_is_rejected(kwargs: dict, message: str) -> None:
    if kwargs.get("camera") == "above":
        kwargs["camera"] = _camera_above()
    with pytest.raises(SegmentationError, match=message):
        crop(grid(), **kwargs)


def test_crop_needs_a_surface_mesh() -> None:
    with pytest.raises(SegmentationError, match="crop needs a SurfaceMesh; got ndarray"):
        crop(np.zeros((3, 3)), vertices=[0])  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ([0, 0, 0], [0.1, 0.0, 0.1]),
            r"Box3D half_extents must all be > 0 metres; got \[0.1, 0.0, 0.1\]",
        ),
        (([0, 0, 0], [0.1, -0.2, 0.1]), "Box3D half_extents must all be > 0 metres"),
        (([0, 0], [0.1, 0.1, 0.1]), r"Box3D center must have shape \(3,\); got \(2,\)"),
        (([0, 0, np.inf], [0.1, 0.1, 0.1]), "Box3D center must be finite"),
        (
            ([0, 0, 0], [0.1, 0.1, 0.1], 2 * np.eye(3)),
            r"Box3D rotation must be a rotation matrix \(orthonormal, det \+1\)",
        ),
        (
            ([0, 0, 0], [0.1, 0.1, 0.1], np.diag([1.0, 1.0, -1.0])),
            "Box3D rotation must be a rotation matrix",
        ),
    ],
)
def test_bad_boxes_are_rejected(args: tuple, message: str) -> None:
    with pytest.raises(SegmentationError, match=message):
        Box3D(*args)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"intrinsics": np.eye(2)}, r"camera intrinsics K must have shape \(3, 3\)"),
        ({"intrinsics": np.diag([-1.0, 1.0, 1.0])}, r"fx, fy > 0"),
        (
            {"intrinsics": np.array([[1.0, 0, 0], [0, 1, 0], [0, 1, 1]])},
            r"\[0, 0, 1\]\] with fx, fy > 0",
        ),
        ({"T_world_camera": np.eye(3)}, r"camera T_world_camera must have shape \(4, 4\)"),
        ({"T_world_camera": np.diag([1.0, 1.0, 1.0, 2.0])}, r"last row \[0, 0, 0, 1\]"),
        (
            {"T_world_camera": np.diag([2.0, 1.0, 1.0, 1.0])},
            "camera T_world_camera rotation must be a rotation matrix",
        ),
        ({"width": 0}, "camera width must be a positive integer; got 0"),
        ({"height": 480.0}, "camera height must be a positive integer; got 480.0"),
    ],
)
def test_bad_cameras_are_rejected(change: dict, message: str) -> None:
    args = {"intrinsics": np.eye(3), "T_world_camera": np.eye(4), "width": 640, "height": 480}
    args.update(change)
    with pytest.raises(SegmentationError, match=message):
        PinholeCamera(**args)
