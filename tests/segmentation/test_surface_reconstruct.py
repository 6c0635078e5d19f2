"""Poisson reconstruction against analytic surfaces: accuracy, area, trimming, orientation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate
from scipy.spatial import cKDTree

from segmentation.errors import PointCloudError, SegmentationError
from segmentation.surface_boundary import boundary_contours, boundary_loops
from segmentation.surface_reconstruct import (
    CELL_MAX_M,
    CELL_MIN_M,
    MIN_SURFACE_POINTS,
    default_trim_distance,
    poisson_grid,
    reconstruct_surface,
    task_cell_m,
)

DEPTH = 7  # fine enough for these 0.2-0.4 m patches (~2-3 mm cells), fast in tests


def _plane_patch(n: int = 6000, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.c_[rng.uniform(0, 0.4, n), rng.uniform(0, 0.3, n), rng.normal(0, 2e-4, n)]


def _sphere_cap(radius: float, height: float, n: int, seed: int) -> np.ndarray:
    """Area-uniform samples of the cap z >= radius - height (Archimedes: z is uniform)."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(radius - height, radius, n)
    phi = rng.uniform(0, 2 * np.pi, n)
    r = np.sqrt(radius**2 - z**2)
    return np.c_[r * np.cos(phi), r * np.sin(phi), z]


def _max_distance_to(points: np.ndarray, vertices: np.ndarray) -> float:
    return float(cKDTree(points).query(vertices)[0].max())


@pytest.fixture(scope="module")
def plane() -> tuple[np.ndarray, object]:
    points = _plane_patch()
    return points, reconstruct_surface(points, depth=DEPTH)


def test_plane_patch_is_reproduced_without_extrapolation(plane) -> None:
    points, mesh = plane
    assert np.mean(np.abs(mesh.vertices[:, 2])) < 1e-4
    assert mesh.area_m2 == pytest.approx(0.4 * 0.3, rel=0.03)
    threshold = default_trim_distance(points, depth=DEPTH)
    assert _max_distance_to(points, mesh.vertices) <= threshold * 1.001
    # The rim stays close to the data: at most one point spacing (< 3 mm) past the patch.
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    np.testing.assert_array_less([-0.003, -0.003], lo[:2])
    np.testing.assert_array_less(hi[:2], [0.403, 0.303])


def test_plane_patch_normals_all_point_up_and_its_rim_is_one_loop(plane) -> None:
    _, mesh = plane
    # All on one side; the rim's small clipped triangles tilt a little, the rest is flat.
    assert np.all(mesh.vertex_normals[:, 2] > 0.8)
    assert np.mean(mesh.vertex_normals[:, 2] > 0.99) > 0.95
    loops = boundary_contours(mesh)
    assert len(loops) == 1 and not loops[0].is_hole
    assert loops[0].length_m == pytest.approx(2 * (0.4 + 0.3), rel=0.06)
    assert loops[0].area_m2 == pytest.approx(0.12, rel=0.03)


def test_sphere_cap_is_reproduced_with_outward_normals() -> None:
    radius, height = 0.2, 0.05
    points = _sphere_cap(radius, height, 6000, seed=1)
    mesh = reconstruct_surface(points, depth=DEPTH)
    radial = np.linalg.norm(mesh.vertices, axis=1) - radius
    assert np.mean(np.abs(radial)) < 2e-4
    assert mesh.area_m2 == pytest.approx(2 * np.pi * radius * height, rel=0.03)
    assert _max_distance_to(points, mesh.vertices) <= default_trim_distance(points, depth=DEPTH)
    outward = mesh.vertices / np.linalg.norm(mesh.vertices, axis=1, keepdims=True)
    assert np.all(np.sum(mesh.vertex_normals * outward, axis=1) > 0.8)
    (rim,) = boundary_loops(mesh)
    rim_radius = np.sqrt(radius**2 - (radius - height) ** 2)
    assert np.sum(np.linalg.norm(rim - np.roll(rim, -1, axis=0), axis=1)) == pytest.approx(
        2 * np.pi * rim_radius, rel=0.06
    )


def test_paraboloid_is_reproduced_and_its_area_matches_the_integral() -> None:
    a, r_max = 2.0, 0.15
    rng = np.random.default_rng(2)
    xy = rng.uniform(-r_max, r_max, (40000, 2))
    xy = xy[np.hypot(xy[:, 0], xy[:, 1]) < r_max]
    # Area-uniform: accept by the surface element sqrt(1 + |grad z|²).
    element = np.sqrt(1 + 4 * a**2 * np.sum(xy**2, axis=1))
    xy = xy[rng.uniform(0, element.max(), len(xy)) < element][:6000]
    points = np.c_[xy, a * np.sum(xy**2, axis=1)]
    mesh = reconstruct_surface(points, depth=DEPTH)
    v = mesh.vertices
    assert np.mean(np.abs(v[:, 2] - a * (v[:, 0] ** 2 + v[:, 1] ** 2))) < 2e-4
    area = 2 * np.pi * integrate.quad(lambda r: r * np.sqrt(1 + 4 * a**2 * r**2), 0, r_max)[0]
    assert mesh.area_m2 == pytest.approx(area, rel=0.03)
    assert _max_distance_to(points, v) <= default_trim_distance(points, depth=DEPTH)
    assert np.all(mesh.vertex_normals[:, 2] > 0)


def test_normals_face_the_given_camera() -> None:
    points = _plane_patch(3000, seed=4)
    below = reconstruct_surface(points, depth=6, orient_towards=[0.2, 0.15, -1.0])
    above = reconstruct_surface(points, depth=6, orient_towards=[0.2, 0.15, 1.0])
    assert np.all(below.vertex_normals[:, 2] < -0.99)
    assert np.all(above.vertex_normals[:, 2] > 0.99)


def test_given_normals_decide_the_side_of_the_surface() -> None:
    points = _plane_patch(3000, seed=5)
    down = np.tile([0.0, 0.0, -1.0], (len(points), 1))
    mesh = reconstruct_surface(points, normals=down * 3.0, depth=6)  # any length is accepted
    assert np.all(mesh.vertex_normals[:, 2] < -0.99)


def test_estimated_normals_of_a_tilted_folded_sheet_are_consistent() -> None:
    """A sheet folded into a half cylinder (normals turn through 180°) tilted by 30°."""
    rng = np.random.default_rng(6)
    theta = rng.uniform(0, np.pi, 4000)
    y = rng.uniform(0, 0.3, 4000)
    radius = 0.08
    local = np.c_[radius * np.cos(theta), y, radius * np.sin(theta)]
    tilt = np.deg2rad(30)
    R = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
    points = local @ R.T
    mesh = reconstruct_surface(points, depth=DEPTH)
    # Outward from the cylinder axis (the y axis, tilted): the sign agrees everywhere.
    axis = R @ [0.0, 1.0, 0.0]
    radial = mesh.vertices - np.outer(mesh.vertices @ axis, axis)
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    assert np.all(np.sum(mesh.vertex_normals * radial, axis=1) > 0.8)
    assert mesh.area_m2 == pytest.approx(np.pi * radius * 0.3, rel=0.04)


def test_a_hole_in_the_data_stays_a_hole() -> None:
    points = _plane_patch(7000, seed=7)
    hole_r = 0.05
    points = points[np.hypot(points[:, 0] - 0.2, points[:, 1] - 0.15) > hole_r]
    mesh = reconstruct_surface(points, depth=DEPTH)
    outer, hole = boundary_contours(mesh)
    assert not outer.is_hole and hole.is_hole
    assert outer.length_m == pytest.approx(1.4, rel=0.06)
    # The rim of the hole follows the (ragged, random) data rim: within 3 mm of the circle.
    rho = np.hypot(hole.points[:, 0] - 0.2, hole.points[:, 1] - 0.15)
    assert np.all(np.abs(rho - hole_r) < 0.003)
    assert mesh.area_m2 == pytest.approx(0.12 - np.pi * hole_r**2, rel=0.03)


def test_a_closed_sphere_stays_closed_and_has_no_boundary() -> None:
    rng = np.random.default_rng(8)
    points = rng.normal(size=(4000, 3))
    points = 0.1 * points / np.linalg.norm(points, axis=1, keepdims=True)
    mesh = reconstruct_surface(points, depth=6, density_quantile=0.0)
    assert mesh.area_m2 == pytest.approx(4 * np.pi * 0.1**2, rel=0.03)
    assert np.all(np.sum(mesh.vertex_normals * mesh.vertices, axis=1) > 0)
    with pytest.raises(SegmentationError, match="the mesh is closed"):
        boundary_loops(mesh)


def test_same_input_gives_the_same_surface() -> None:
    points = _plane_patch(2000, seed=9)
    first = reconstruct_surface(points, depth=6)
    second = reconstruct_surface(points, depth=6)
    np.testing.assert_array_equal(first.triangles, second.triangles)
    np.testing.assert_allclose(first.vertices, second.vertices)


@pytest.mark.parametrize(
    ("points", "kwargs", "error", "message"),
    [
        (
            np.zeros((0, 3)),
            {},
            PointCloudError,
            r"too few points for a surface: got 0, need at least 30",
        ),
        (np.zeros((12, 3)), {}, PointCloudError, r"got 12, need at least 30"),
        (np.zeros((50, 2)), {}, PointCloudError, r"points must have shape \(N, 3\); got \(50, 2\)"),
        (
            "nan",
            {},
            PointCloudError,
            r"points must be finite; got 1 non-finite value \(first at row 7\)",
        ),
        (
            "ok",
            {"normals": np.ones((10, 3))},
            PointCloudError,
            r"normals must have the shape of points \(200, 3\); got \(10, 3\)",
        ),
        ("ok", {"normals": np.zeros((200, 3))}, PointCloudError, "normals must be non-zero; row 0"),
        (
            "ok",
            {"normals": np.full((200, 3), np.nan)},
            PointCloudError,
            r"^normals must be finite; got 600 non-finite values \(first at row 0\)$",
        ),
        ("ok", {"depth": 0}, SegmentationError, r"depth must be an integer in 1..14; got 0"),
        ("ok", {"depth": 7.5}, SegmentationError, r"depth must be an integer in 1..14; got 7.5"),
        (
            "ok",
            {"density_quantile": 1.0},
            SegmentationError,
            r"density_quantile must be in \[0, 1\)",
        ),
        ("ok", {"scale": 0.5}, SegmentationError, r"scale must be >= 1"),
        (
            "ok",
            {"orient_towards": [0.0, 1.0]},
            SegmentationError,
            r"orient_towards must be a finite \(3,\) camera position",
        ),
        (
            "ok",
            {"max_distance_m": 0.0},
            SegmentationError,
            r"max_distance_m must be > 0 metres; got 0.0",
        ),
        (
            "ok",
            {"max_distance_m": 0.01, "rim_offset_m": 0.02},
            SegmentationError,
            r"rim_offset_m must be in \[0, max_distance_m = 0.01\]",
        ),
        (
            "ok",
            {"min_component_fraction": -0.1},
            SegmentationError,
            r"min_component_fraction must be in \[0, 1\)",
        ),
        (np.ones((40, 3)), {}, PointCloudError, "all 40 points coincide"),
    ],
)
def test_bad_input_is_rejected_with_a_specific_message(points, kwargs, error, message) -> None:
    if isinstance(points, str):
        good = _plane_patch(200, seed=10)
        if points == "nan":
            good[7, 1] = np.nan
        points = good
    with pytest.raises(error, match=message):
        reconstruct_surface(points, **kwargs)


def test_minimum_point_count_is_the_documented_one() -> None:
    assert MIN_SURFACE_POINTS == 30
    with pytest.raises(PointCloudError, match="got 29, need at least 30"):
        reconstruct_surface(_plane_patch(29))


def _grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    xs = np.linspace(0.0, 1.0, n + 1)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    V = np.c_[X.ravel(), Y.ravel(), np.zeros(X.size)]
    i, j = (a.ravel() for a in np.meshgrid(np.arange(n), np.arange(n), indexing="ij"))
    a, b = i * (n + 1) + j, (i + 1) * (n + 1) + j
    return V, np.vstack([np.c_[a, b, b + 1], np.c_[a, b + 1, a + 1]])


def test_pinholes_are_filled_and_real_holes_kept() -> None:
    from segmentation.surface import SurfaceMesh
    from segmentation.surface_reconstruct import _fill_small_holes

    V, T = _grid(10)
    centre = 5 * 11 + 5
    pinhole = T[~np.any(T == centre, axis=1)]  # hexagonal hole, perimeter 0.4 + 0.2 √2
    filled_V, filled_T = _fill_small_holes(V, pinhole, max_perimeter_m=0.7)
    filled = SurfaceMesh.from_arrays(filled_V, filled_T)
    assert filled.area_m2 == pytest.approx(1.0)
    assert len(boundary_contours(filled)) == 1  # only the rim is left
    assert np.all(filled.triangle_normals[:, 2] > 0.99)  # the fan is wound like the mesh
    _, kept_T = _fill_small_holes(V, pinhole, max_perimeter_m=0.6)
    np.testing.assert_array_equal(kept_T, pinhole)


def _dense_half(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.c_[rng.uniform(0, 0.2, 5000), rng.uniform(0, 0.3, 5000), rng.normal(0, 2e-4, 5000)]


def test_a_density_quantile_drops_the_sparsely_sampled_half() -> None:
    rng = np.random.default_rng(11)
    sparse = np.c_[rng.uniform(0.2, 0.4, 500), rng.uniform(0, 0.3, 500), np.zeros(500)]
    points = np.vstack([_dense_half(11), sparse])  # one tenth of the density on the right
    # Bridge the sparse half's ~5 mm spacing so that only the density decides.
    everything = reconstruct_surface(points, depth=DEPTH, density_quantile=0.0, max_distance_m=0.02)
    trimmed = reconstruct_surface(points, depth=DEPTH, density_quantile=0.2, max_distance_m=0.02)
    assert everything.area_m2 == pytest.approx(0.12, rel=0.05)
    assert everything.vertices[:, 0].max() > 0.39
    assert trimmed.area_m2 == pytest.approx(0.06, rel=0.05)
    assert trimmed.vertices[:, 0].max() < 0.21


def test_a_small_detached_blob_is_dropped() -> None:
    rng = np.random.default_rng(12)
    blob = np.c_[rng.normal(0.1, 0.004, (80, 2)), rng.normal(0.08, 0.004, 80)]  # 8 cm above
    points = np.vstack([_dense_half(12), blob])
    mesh = reconstruct_surface(points, depth=DEPTH)
    assert mesh.vertices[:, 2].max() < 0.005
    assert len(boundary_loops(mesh)) == 1
    kept = reconstruct_surface(points, depth=DEPTH, min_component_fraction=0.0)
    assert kept.vertices[:, 2].max() > 0.07


# --------------------------------------------------------------------------- thinning
def _distance_to_mesh(mesh, points: np.ndarray) -> np.ndarray:
    """Exact point-to-triangle distances (open3d's raycasting scene, the reference)."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(mesh.vertices.astype(np.float32)),
        o3d.core.Tensor(mesh.triangles.astype(np.uint32)),
    )
    return scene.compute_distance(o3d.core.Tensor(points.astype(np.float32))).numpy()


def _fit_sizes(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Record how many points reach normal estimation and Poisson."""
    import segmentation.surface_reconstruct as sr

    sizes: list[int] = []
    real = sr.oriented_cloud

    def spy(points, normals, camera):
        sizes.append(len(points))
        return real(points, normals, camera)

    monkeypatch.setattr(sr, "oriented_cloud", spy)
    return sizes


DENSE = 30_000  # ~1 mm spacing on the 0.4 x 0.3 m patch; cells of 3.4 mm at depth 7


@pytest.fixture(scope="module")
def dense_plane() -> tuple[np.ndarray, object, object, list[int]]:
    points = _plane_patch(DENSE, seed=13)
    with pytest.MonkeyPatch.context() as mp:
        sizes = _fit_sizes(mp)
        thinned = reconstruct_surface(points, depth=DEPTH)
        full = reconstruct_surface(points, depth=DEPTH, downsample=False)
    return points, thinned, full, sizes


def test_a_dense_cloud_is_thinned_to_about_one_point_per_cell(dense_plane, monkeypatch) -> None:
    *_, sizes = dense_plane
    cell = 1.1 * 0.4 / 2**DEPTH
    # Occupied voxels of one cell: with about three points per voxel, all but exp(-3) = 5 % of
    # the patch's area / cell² voxels, at most every voxel of its bounding rectangle.
    voxels = 0.12 / cell**2
    occupied = voxels * (1 - np.exp(-DENSE / voxels))
    assert 0.97 * occupied <= sizes[0] <= (0.4 / cell + 1) * (0.3 / cell + 1)
    assert sizes[1] == DENSE
    # A sparse cloud (spacing about one cell) is left as it is.
    sparse = _fit_sizes(monkeypatch)
    reconstruct_surface(_plane_patch(3000, seed=4), depth=6)
    assert sparse == [3000]


def test_the_thinned_plane_stays_on_the_plane_and_near_the_unthinned_surface(dense_plane) -> None:
    points, thinned, full, _ = dense_plane
    cell = 1.1 * 0.4 / 2**DEPTH
    # Against the analytic plane z = 0 (noise 0.2 mm). Measured: mean 0.03 mm, max 0.36 mm.
    assert np.mean(np.abs(thinned.vertices[:, 2])) < 1e-4
    assert np.max(np.abs(thinned.vertices[:, 2])) < 0.2 * cell
    assert thinned.area_m2 == pytest.approx(0.12, rel=0.02)
    assert thinned.area_m2 == pytest.approx(full.area_m2, rel=0.01)
    # Against the unthinned surface, both ways. Measured: mean 0.035 mm (cell / 100), max
    # 0.76 mm (cell / 4.5, at the rim). Asserted: mean < cell / 20, max < cell / 3.
    both = np.r_[
        _distance_to_mesh(full, thinned.vertices), _distance_to_mesh(thinned, full.vertices)
    ]
    assert np.mean(both) < cell / 20
    assert np.max(both) < cell / 3
    # The rim is still cut against every input point.
    limit = default_trim_distance(points, depth=DEPTH)
    assert _max_distance_to(points, thinned.vertices) <= limit * 1.001
    assert len(boundary_contours(thinned)) == 1


def test_the_thinned_sphere_cap_stays_on_the_sphere_and_near_the_unthinned_surface() -> None:
    radius, height, depth = 0.2, 0.05, 6
    points = _sphere_cap(radius, height, DENSE, seed=14)
    thinned = reconstruct_surface(points, depth=depth)
    full = reconstruct_surface(points, depth=depth, downsample=False)
    extent = 2 * np.sqrt(radius**2 - (radius - height) ** 2)
    cell = 1.1 * extent / 2**depth
    # Measured: mean radial error 0.04 mm; deviation from the unthinned surface mean 0.04 mm,
    # max 0.65 mm (cell / 7).
    radial = np.linalg.norm(thinned.vertices, axis=1) - radius
    assert np.mean(np.abs(radial)) < 2e-4
    assert thinned.area_m2 == pytest.approx(2 * np.pi * radius * height, rel=0.02)
    outward = thinned.vertices / np.linalg.norm(thinned.vertices, axis=1, keepdims=True)
    assert np.all(np.sum(thinned.vertex_normals * outward, axis=1) > 0.8)
    both = np.r_[
        _distance_to_mesh(full, thinned.vertices), _distance_to_mesh(thinned, full.vertices)
    ]
    assert np.mean(both) < cell / 20
    assert np.max(both) < cell / 3


def test_given_normals_are_used_on_every_point(monkeypatch) -> None:
    """Thinning is for normal estimation: given normals (the pipeline's) keep every point."""
    sizes = _fit_sizes(monkeypatch)
    points = _plane_patch(DENSE, seed=15)
    mesh = reconstruct_surface(points, normals=np.tile([0.0, 0.0, -2.0], (DENSE, 1)), depth=6)
    assert sizes == [DENSE]
    assert np.all(mesh.vertex_normals[:, 2] < -0.99)


def test_a_vanishing_erosion_does_not_blow_up_the_rim_sampling() -> None:
    """rim_offset_m a hair below max_distance_m: the rim sampling step stays bounded (1/64
    cell) instead of a quarter of the 1e-12 m erosion (trillions of samples)."""
    points = _plane_patch(3000, seed=16)
    mesh = reconstruct_surface(points, depth=6, max_distance_m=0.02, rim_offset_m=0.02 - 1e-12)
    uneroded = reconstruct_surface(points, depth=6, max_distance_m=0.02, rim_offset_m=0.02)
    assert mesh.area_m2 == pytest.approx(uneroded.area_m2, rel=0.005)


def test_a_cloud_in_millimetres_gives_the_same_surface_scaled() -> None:
    """Every length inside is relative to the cloud (cells, spacing, trimming), so a cloud in
    millimetres costs the same and gives the metre surface scaled by 1000 (no absolute radius
    that could make a neighbour query grow with N²)."""
    points = _plane_patch(3000, seed=17)
    metres = reconstruct_surface(points, depth=6)
    millimetres = reconstruct_surface(points * 1000.0, depth=6)
    assert millimetres.area_m2 == pytest.approx(metres.area_m2 * 1e6, rel=1e-3)
    assert len(millimetres.triangles) == pytest.approx(len(metres.triangles), rel=0.01)


# -- the task's cell: depth and cube from a target cell size ------------------------------------


@pytest.mark.parametrize("cell", [0.0031, 0.0078, 0.02])
def test_poisson_grid_gives_exactly_the_asked_cell_at_the_least_depth(cell: float) -> None:
    points = _plane_patch(500)
    extent = float(np.ptp(points, axis=0).max())
    depth, scale = poisson_grid(points, cell)
    assert depth == int(np.ceil(np.log2(1.1 * extent / cell)))
    assert scale * extent / 2**depth == pytest.approx(cell, rel=1e-12)
    assert 1.1 <= scale < 2.2  # one depth less would need a cube below 1.1 x the extent


@pytest.mark.parametrize(
    ("noise", "radius", "expected"),
    [
        (0.0015, 0.0625, 0.0625 / 4),  # rgbd, Ø125 mm pad: the pad decides
        (0.0015, 0.025, 0.00625),  # rgbd, Ø50 mm pad: the pad (6.25 mm > 2 x 1.5 mm noise)
        (0.006, 0.025, 0.012),  # noisy scan: twice the noise decides
        (0.01, 0.0625, 0.02),  # hmd: capped at CELL_MAX_M
        (0.0, 0.004, 0.001),  # floored at CELL_MIN_M
    ],
)
def test_task_cell_is_the_coarser_of_noise_and_pad_detail_within_bounds(
    noise: float, radius: float, expected: float
) -> None:
    assert task_cell_m(noise, radius) == pytest.approx(expected)
    assert CELL_MIN_M <= expected <= CELL_MAX_M


def test_surface_at_a_given_cell_follows_the_plane_and_its_mesh_scales_with_the_cell() -> None:
    points = _plane_patch()
    edges = {}
    for cell in (0.004, 0.008):
        mesh = reconstruct_surface(
            points, normals=np.tile([0.0, 0, 1], (len(points), 1)), cell_m=cell
        )
        assert np.mean(np.abs(mesh.vertices[:, 2])) < 1e-4
        assert mesh.area_m2 == pytest.approx(0.12, rel=0.05)
        tri = mesh.triangles
        e = np.linalg.norm(mesh.vertices[tri[:, 1]] - mesh.vertices[tri[:, 0]], axis=1)
        edges[cell] = float(np.median(e))
        # Marching cubes on the finest cells: a plane parallel to the grid gets edges of one cell.
        assert edges[cell] == pytest.approx(cell, rel=0.25)
    assert edges[0.008] / edges[0.004] == pytest.approx(2.0, rel=0.2)


@pytest.mark.parametrize(
    ("cell", "message"),
    [
        (0.0, "cell_m must be a finite length > 0 metres; got 0.0"),
        (-0.01, "cell_m must be a finite length > 0 metres"),
        (float("nan"), "cell_m must be a finite length > 0 metres; got nan"),
        (1e-6, r"cell_m = 1e-06 m is too fine for an extent of 0.39.. m: it needs octree depth 19"),
    ],
)
def test_a_bad_cell_is_refused(cell: float, message: str) -> None:
    with pytest.raises(SegmentationError, match=message):
        reconstruct_surface(_plane_patch(500), cell_m=cell)


def test_bad_noise_or_radius_for_the_task_cell_is_refused() -> None:
    with pytest.raises(SegmentationError, match="noise_sigma_m must be a finite length >= 0"):
        task_cell_m(-0.001, 0.06)
    with pytest.raises(SegmentationError, match="tool_radius_m must be a finite length >= 0"):
        task_cell_m(0.001, float("inf"))


def test_subdivisions_halve_the_edges_and_keep_the_surface() -> None:
    points = _plane_patch()
    normals = np.tile([0.0, 0, 1], (len(points), 1))
    coarse = reconstruct_surface(points, normals=normals, cell_m=0.008)
    fine = reconstruct_surface(points, normals=normals, cell_m=0.008, subdivisions=2)

    def median_edge(mesh) -> float:  # type: ignore[no-untyped-def]
        t = mesh.triangles
        return float(
            np.median(np.linalg.norm(mesh.vertices[t[:, 1]] - mesh.vertices[t[:, 0]], axis=1))
        )

    assert len(fine.triangles) == 16 * len(coarse.triangles)
    assert median_edge(fine) == pytest.approx(median_edge(coarse) / 4, rel=0.1)
    assert fine.area_m2 == pytest.approx(coarse.area_m2, rel=1e-9)  # same triangles, split
    assert np.max(np.abs(fine.vertices[:, 2])) <= np.max(np.abs(coarse.vertices[:, 2])) + 1e-12


@pytest.mark.parametrize("bad", [-1, 5, 1.5, True])
def test_bad_subdivisions_are_refused(bad: object) -> None:
    with pytest.raises(SegmentationError, match=r"subdivisions must be an integer in 0\.\.4"):
        reconstruct_surface(_plane_patch(500), subdivisions=bad)  # type: ignore[arg-type]
