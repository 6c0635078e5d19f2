"""find_obstacles: what stands proud of the edited surface next to it, and what does not."""

from __future__ import annotations

import numpy as np
import pytest

from planning import PlanningError, find_obstacles
from segmentation import SurfaceMesh


def _plane_mesh(half: float = 0.2, n: int = 20) -> SurfaceMesh:
    xs = np.linspace(-half, half, n + 1)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    V = np.c_[X.ravel(), Y.ravel(), np.zeros(X.size)]
    T = []
    for i in range(n):
        for j in range(n):
            a, b = i * (n + 1) + j, (i + 1) * (n + 1) + j
            T += [[a, b, b + 1], [a, b + 1, a + 1]]
    return SurfaceMesh.from_arrays(V, np.array(T))


def test_a_block_standing_2_cm_proud_beside_the_region_is_found_and_noise_is_not():
    rng = np.random.default_rng(0)
    mesh = _plane_mesh()
    surface = np.c_[rng.uniform(-0.2, 0.2, (4000, 2)), rng.normal(0, 0.0015, 4000)]
    # A 4 x 4 cm block top 2 cm high, just beyond the region's edge at x = 0.2.
    block = np.c_[rng.uniform(0.21, 0.25, (300, 1)), rng.uniform(-0.02, 0.02, (300, 1))]
    block = np.c_[block, np.full(300, 0.02)]
    # A far block (beyond tool radius + 2 cm) does not count.
    far = block + np.array([0.3, 0.0, 0.0])
    pts = np.vstack([surface, block, far])
    found = find_obstacles(pts, mesh, tool_radius=0.0625, min_height_m=0.015)
    assert len(found) == len(block)
    np.testing.assert_allclose(np.sort(found[:, 0]), np.sort(block[:, 0]))


def _noisy_scene(seed: int) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """An HMD-like cloud: a plane on a 1.75 cm grid and a 10 x 10 cm block top 2 cm high just
    beyond the region's edge (x = 0.2), 1 cm isotropic Gaussian noise on every point."""
    rng = np.random.default_rng(seed)
    g = np.arange(-0.35, 0.35, 0.0175)
    X, Y = np.meshgrid(g, g, indexing="ij")
    block = (0.21, -0.05, 0.31, 0.05)
    on_block = (X >= block[0]) & (X <= block[2]) & (Y >= block[1]) & (Y <= block[3])
    pts = np.c_[X.ravel(), Y.ravel(), np.where(on_block.ravel(), 0.02, 0.0)]
    return pts + rng.normal(0.0, 0.01, pts.shape), block


def test_a_2_cm_block_under_1_cm_noise_is_found_and_the_plane_is_not():
    # Over 10 seeds: the per-point rule this replaces found plane points (a single point 1.5 cm
    # up is 7 % of a 1 cm-noise plane) and missed most of the block.
    mesh = _plane_mesh()
    for seed in range(10):
        pts, (x0, y0, x1, y1) = _noisy_scene(seed)
        found = find_obstacles(pts, mesh, tool_radius=0.0625, min_height_m=0.01, noise_m=0.01)
        # The region's rim next to the block (mesh vertices at x = 0.2) is kept out too, only
        # next to it (within the votes' reach, ~5 cm here); the cloud's points found lie at most
        # 4 sigma outside the block (the noise's blur).
        rim = (found[:, 2] == 0.0) & (np.abs(found[:, 0] - 0.2) < 1e-12)
        dx = np.maximum(np.maximum(x0 - found[:, 0], found[:, 0] - x1), 0.0)
        dy = np.maximum(np.maximum(y0 - found[:, 1], found[:, 1] - y1), 0.0)
        assert np.hypot(dx, dy)[~rim].max() <= 0.04, seed
        assert np.abs(found[rim, 1]).max(initial=0.0) <= 0.05 + 0.08, seed
        # The block's side facing the region is kept out along its whole length: every point
        # of it has a found point within 2 cm.
        side = np.c_[np.full(11, x0), np.linspace(y0, y1, 11)]
        gap = np.linalg.norm(side[:, None, :] - found[None, :, :2], axis=2).min(axis=1)
        assert gap.max() <= 0.02, seed


def test_what_lies_below_the_rim_of_a_curved_region_is_not_an_obstacle():
    # A dome cap region; the floor around it is lower than the rim, though it lies on the tool
    # side of the rim's tilted normals.
    r, h = 0.06, 0.04
    u, v = np.meshgrid(np.linspace(-0.05, 0.05, 41), np.linspace(-0.05, 0.05, 41))
    keep = u**2 + v**2 <= 0.05**2
    z = np.sqrt(r**2 - u[keep] ** 2 - v[keep] ** 2) - (r - h)
    from scipy.spatial import Delaunay

    xy = np.c_[u[keep], v[keep]]
    mesh = SurfaceMesh.from_arrays(np.c_[xy, z], Delaunay(xy).simplices)
    if mesh.triangle_normals[:, 2].mean() < 0:
        mesh = SurfaceMesh.from_arrays(mesh.vertices, mesh.triangles[:, ::-1])
    ring = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    floor = np.concatenate(
        [np.c_[rr * np.cos(ring), rr * np.sin(ring), np.zeros(400)] for rr in (0.06, 0.07, 0.08)]
    )
    assert len(find_obstacles(floor, mesh, tool_radius=0.025, min_height_m=0.005)) == 0


def test_bad_arguments_name_what_is_accepted():
    mesh = _plane_mesh()
    pts = np.zeros((5, 3))
    with pytest.raises(PlanningError, match="tool_radius must be > 0"):
        find_obstacles(pts, mesh, tool_radius=0.0, min_height_m=0.01)
    with pytest.raises(PlanningError, match=r"min_height_m must be in \(0, 0.3\)"):
        find_obstacles(pts, mesh, tool_radius=0.05, min_height_m=0.5)
    with pytest.raises(PlanningError, match="surface must have vertices"):
        find_obstacles(pts, object(), tool_radius=0.05, min_height_m=0.01)
    with pytest.raises(PlanningError, match=r"noise_m must be >= 0 m"):
        find_obstacles(pts, mesh, tool_radius=0.05, min_height_m=0.01, noise_m=-0.001)
    with pytest.raises(PlanningError, match="surface must have triangles"):
        find_obstacles(
            pts,
            type("V", (), {"vertices": np.zeros((3, 3))})(),
            tool_radius=0.05,
            min_height_m=0.01,
        )
    with pytest.raises(PlanningError, match=r"ignore must be a bool mask of shape \(5,\)"):
        find_obstacles(pts, mesh, tool_radius=0.05, min_height_m=0.01, ignore=[True])
    with pytest.raises(PlanningError, match=r"object_points must have shape \(N, 3\)"):
        find_obstacles(np.zeros((5, 2)), mesh, tool_radius=0.05, min_height_m=0.01)


def test_only_the_rim_facing_a_block_is_kept_out_not_the_edge_beside_it():
    # A 10 x 10 cm block top 2 cm high beyond the region's edge x = 0.2, at its corner
    # (y 0.1-0.2), as the box's protectors stand at its top's corners; HMD-like noise. The rim
    # x = 0.2 facing the block is kept out; the rim y = 0.2 beside it (the workpiece's own
    # edge, whose outward normal points away from the block) is not, except right at the
    # corner. Before, every rim vertex within the votes' reach counted (10 cm of the edge).
    mesh = _plane_mesh()
    for seed in range(3):
        rng = np.random.default_rng(seed)
        g = np.arange(-0.35, 0.35, 0.0175)
        X, Y = np.meshgrid(g, g, indexing="ij")
        on_block = (X >= 0.21) & (X <= 0.31) & (Y >= 0.1) & (Y <= 0.2)
        pts = np.c_[X.ravel(), Y.ravel(), np.where(on_block.ravel(), 0.02, 0.0)]
        pts = pts + rng.normal(0.0, 0.01, pts.shape)
        found = find_obstacles(pts, mesh, tool_radius=0.0625, min_height_m=0.01, noise_m=0.01)
        rim = found[found[:, 2] == 0.0]
        beside = rim[np.abs(rim[:, 1] - 0.2) < 1e-12]
        assert beside[:, 0].min(initial=0.2) >= 0.2 - 0.03, seed
        side = np.c_[np.full(6, 0.2), np.linspace(0.1, 0.2, 6)]
        gap = np.linalg.norm(side[:, None, :] - found[None, :, :2], axis=2).min(axis=1)
        assert gap.max() <= 0.02, seed
