"""Picking, the client camera, screen rectangles and the projector mapping, against hand computations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from interfaces.web import ProjectorConfig, client_camera, downsample_indices, pick_point
from interfaces.web.projector import world_to_projector_pixels
from interfaces.web.scene import point_colours, quaternion_from_matrix, screen_rect_pixels

FOV = math.radians(60.0)
H = 600
# one pixel at the image centre subtends 2 tan(30 deg) / 600 = 1.9245e-3 rad


def test_pick_takes_the_point_nearest_the_ray_within_the_pixel_radius():
    pts = np.array(
        [
            [0.010, 0.0, 1.0],  # 0.010 rad off the ray = 5.2 px
            [0.004, 0.0, 1.0],  # 0.004 rad = 2.1 px: nearest
            [0.0, 0.05, 1.0],  # 26 px: outside 12 px
        ]
    )
    k = pick_point(pts, (0, 0, 0), (0, 0, 2.0), fov_rad=FOV, image_height=H, radius_px=12)
    assert k == 1
    # radius 2 px (0.00385 rad) excludes all three: 0.004 rad is just outside
    assert pick_point(pts, (0, 0, 0), (0, 0, 1), fov_rad=FOV, image_height=H, radius_px=2) is None


def test_pick_prefers_the_front_surface_over_a_point_behind_it_on_the_ray():
    pts = np.array(
        [[0.0, 0.0, 2.0], [0.006, 0.0, 1.0]]
    )  # behind, exactly on the ray / front, 3.1 px off
    k = pick_point(pts, (0, 0, 0), (0, 0, 1), fov_rad=FOV, image_height=H, radius_px=12)
    assert k == 1
    # with a depth band covering both, the one on the ray wins
    k = pick_point(
        pts, (0, 0, 0), (0, 0, 1), fov_rad=FOV, image_height=H, radius_px=12, depth_band_m=1.5
    )
    assert k == 0


def test_pick_ignores_points_behind_the_camera_and_rejects_a_bad_ray():
    pts = np.array([[0.0, 0.0, -1.0]])
    assert pick_point(pts, (0, 0, 0), (0, 0, 1), fov_rad=FOV, image_height=H) is None
    with pytest.raises(ValueError, match="ray_direction"):
        pick_point(pts, (0, 0, 0), (0, 0, 0), fov_rad=FOV, image_height=H)
    with pytest.raises(ValueError, match="fov_rad"):
        pick_point(pts, (0, 0, 0), (0, 0, 1), fov_rad=4.0, image_height=H)


def _pick_reference(pts, o, d, fov, h, radius_px, band):
    """The pick by its definition, with angles from cross products (another formula)."""
    d = d / np.linalg.norm(d)
    rel = pts - o
    depth = rel @ d
    tan = np.linalg.norm(np.cross(rel, d), axis=1) / np.where(depth > 1e-6, depth, np.nan)
    ok = np.flatnonzero(tan <= radius_px * 2 * math.tan(fov / 2) / h)
    if not len(ok):
        return None
    ok = ok[depth[ok] <= depth[ok].min() + band]
    return int(ok[np.argmin(tan[ok])])


def test_pick_agrees_with_its_definition_on_random_clouds_and_rays():
    rng = np.random.default_rng(3)
    hits = 0
    for _ in range(200):
        pts = rng.uniform(-0.3, 0.3, (2000, 3))
        o = rng.uniform(-1, 1, 3) * np.array([1, 1, 0]) + np.array([0, 0, 1.0])
        d = pts[rng.integers(len(pts))] - o + rng.normal(0, 0.01, 3)
        got = pick_point(pts, o, d, fov_rad=0.9, image_height=600, radius_px=12.0)
        assert got == _pick_reference(pts, o, d, 0.9, 600, 12.0, 0.02)
        hits += got is not None
    assert hits > 150  # the rays mostly hit: the comparison is not between two Nones


def test_downsample_is_seeded_sorted_and_complete_below_the_limit():
    a = downsample_indices(1000, 100, seed=3)
    assert len(a) == 100 and np.all(np.diff(a) > 0)
    assert np.array_equal(a, downsample_indices(1000, 100, seed=3))
    assert not np.array_equal(a, downsample_indices(1000, 100, seed=4))
    assert np.array_equal(downsample_indices(50, 100, seed=0), np.arange(50))
    with pytest.raises(ValueError, match="max_points"):
        downsample_indices(10, 0, seed=0)


def test_point_colours_highlight_exactly_the_inliers():
    c = point_colours(4, np.array([True, False, True, False]))
    assert c[0].tolist() == c[2].tolist() != c[1].tolist() == c[3].tolist()
    assert np.all(point_colours(3, None) == point_colours(3, None)[0])


def test_client_camera_matches_the_viser_convention():
    # camera at (0, 0, 1) looking down -z (world), image x = world +x, image y = world -y
    R = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])
    wxyz = quaternion_from_matrix(R)
    cam = client_camera((0, 0, 1.0), wxyz, FOV, 800, H)
    f = (H / 2) / math.tan(FOV / 2)  # 519.6 px
    uv, depth = cam.project(np.array([[0.0, 0.0, 0.0], [0.1, 0.2, 0.0]]))
    assert uv[0] == pytest.approx([400.0, 300.0])
    assert depth[0] == pytest.approx(1.0)
    assert uv[1] == pytest.approx([400 + f * 0.1, 300 - f * 0.2])


def test_screen_rect_pixels_orders_and_clips():
    assert screen_rect_pixels((0.5, 0.8), (0.25, 0.2), 800, 600) == (200.0, 120.0, 400.0, 480.0)
    assert screen_rect_pixels((-0.1, 0.0), (1.2, 1.0), 100, 50) == (0.0, 0.0, 100.0, 50.0)


def test_world_to_projector_pixels_by_hand():
    K = np.array([[1000.0, 0, 640], [0, 1000.0, 400], [0, 0, 1]])
    # projector 2 m above the origin looking straight down; its x = world x, its y = world -y
    T = np.eye(4)
    T[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]
    T[:3, 3] = [0, 0, 2.0]
    pts = np.array([[0.0, 0.0, 0.0], [0.2, 0.1, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 3.0]])
    uv = world_to_projector_pixels(pts, K, T)
    assert uv[0] == pytest.approx([640, 400])
    assert uv[1] == pytest.approx([640 + 1000 * 0.2 / 2, 400 - 1000 * 0.1 / 2])  # (740, 350)
    assert uv[2] == pytest.approx([640, 400])  # on the axis, 1 m away
    assert np.isnan(uv[3]).all()  # above the projector: behind it


def test_projector_config_from_mapping_and_its_errors():
    data = {
        "K": [[1000, 0, 640], [0, 1000, 400], [0, 0, 1]],
        "T_world_projector": np.eye(4).tolist(),
        "width": 1280,
        "height": 800,
    }
    cfg = ProjectorConfig.from_mapping(data)
    assert cfg.fov_rad == pytest.approx(2 * math.atan(400 / 1000))
    assert cfg.wxyz == pytest.approx([1, 0, 0, 0])
    with pytest.raises(ValueError, match=r"unknown keys \['fx'\], missing keys \['K'\]"):
        ProjectorConfig.from_mapping({**{k: v for k, v in data.items() if k != "K"}, "fx": 1})
    with pytest.raises(ValueError, match="principal point"):
        ProjectorConfig.from_mapping({**data, "K": [[1000, 0, 600], [0, 1000, 400], [0, 0, 1]]})
    with pytest.raises(ValueError, match="fx == fy"):
        ProjectorConfig.from_mapping({**data, "K": [[900, 0, 640], [0, 1000, 400], [0, 0, 1]]})
    with pytest.raises(ValueError, match="width"):
        ProjectorConfig.from_mapping({**data, "width": 0})
