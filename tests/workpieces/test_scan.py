"""Sensor imitation: occlusion, density, noise, outliers, determinism."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import open3d as o3d
import pytest
from scipy.spatial import cKDTree

import workpieces
from workpieces import SENSORS, SensorProfile, Viewpoint, WorkpieceError


@functools.cache
def _scan(name: str, sensor: str = "rgbd", seed: int = 0):
    return workpieces.get(name).scan(sensor, seed=seed)


def _distance_to_mesh(wp, points):
    """Unsigned distance to the workpiece mesh, computed independently with open3d."""
    v, t, _ = wp.mesh()
    mesh = o3d.t.geometry.TriangleMesh()
    mesh.vertex.positions = o3d.core.Tensor(v.astype(np.float32))
    mesh.triangle.indices = o3d.core.Tensor(t.astype(np.int32))
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(mesh)
    return scene.compute_distance(o3d.core.Tensor(points.astype(np.float32))).numpy()


@pytest.mark.parametrize("name", workpieces.names())
def test_rgbd_scan_has_a_realistic_number_of_points(name):
    assert 20_000 <= len(_scan(name).points) <= 150_000


def test_box_scan_from_the_front_sees_no_hidden_face():
    scan = _scan("box")
    n = scan.normals
    body = ~scan.mask("protectors")
    # From the front-top viewpoint the body shows its top (+z) and front (-y) faces only; the
    # protectors also show their inner sides, which face the middle of the box.
    assert not np.any(n[:, 2] < -0.5), "bottom"
    assert not np.any(n[:, 1] > 0.5), "back"
    assert not np.any(np.abs(n[body, 0]) > 0.5), "ends"
    assert np.sum(n[:, 1] < -0.5) > 1000 and np.sum(n[:, 2] > 0.5) > 1000


def test_scan_from_straight_above_sees_only_upward_faces():
    vp = Viewpoint((0.0, 0.0, 1.8), (0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0))
    scan = workpieces.get("box").scan("rgbd", viewpoints=vp, seed=0)
    body = ~scan.mask("protectors")
    np.testing.assert_allclose(
        scan.normals[body], np.tile([0.0, 0.0, 1.0], (body.sum(), 1)), atol=1e-12
    )
    assert np.all(scan.normals[:, 2] >= 0.0)
    assert set(np.unique(scan.region)) == {"top", "protectors"}


def test_chair_scan_does_not_see_the_underside_of_the_seat():
    scan = _scan("chair")
    assert not np.any(scan.normals[:, 2] < -0.5)


def test_rgbd_spacing_on_the_target_is_a_few_millimetres():
    for name in workpieces.names():
        wp = workpieces.get(name)
        exact = dataclasses.replace(SENSORS["rgbd"], noise_sigma_m=0.0)
        scan = wp.scan(exact, seed=0)
        target = scan.points[scan.mask(wp.default_target)]
        d, _ = cKDTree(target).query(target, k=2)
        assert 0.0015 <= np.median(d[:, 1]) <= 0.0035, name


@pytest.mark.parametrize("name", workpieces.names())
def test_hmd_spacing_is_one_and_a_half_to_two_centimetres(name):
    wp = workpieces.get(name)
    exact = dataclasses.replace(SENSORS["hmd"], noise_sigma_m=0.0)
    scan = wp.scan(exact, seed=0)
    target = scan.mask(wp.default_target)
    # Spacing as the side of the area each point stands for, and as nearest-neighbour distance.
    spacing = np.sqrt(wp.region_area_m2(wp.default_target) / target.sum())
    assert 0.015 <= spacing <= 0.02
    d, _ = cKDTree(scan.points[target]).query(scan.points[target], k=2)
    assert 0.010 <= np.median(d[:, 1]) <= 0.020


@pytest.mark.parametrize("sensor", ["rgbd", "hmd"])
def test_noise_sigma_matches_the_profile(sensor):
    wp = workpieces.get("box")
    scan = _scan("box", sensor)
    # Away from edges of the top, the distance to the mesh is |normal noise component| ~ |N(0, s)|.
    top = scan.mask("top") & (np.abs(scan.points[:, 0]) < 0.6) & (np.abs(scan.points[:, 1]) < 0.1)
    d = _distance_to_mesh(wp, scan.points[top])
    sigma = SENSORS[sensor].noise_sigma_m
    assert np.sqrt(np.mean(d**2)) == pytest.approx(sigma, rel=0.05 if sensor == "rgbd" else 0.15)
    # The noise is isotropic: the in-plane offsets can't be seen, but z residuals are signed.
    assert np.mean(scan.points[top, 2] - 0.43) == pytest.approx(0.0, abs=sigma * 0.1)


def test_noiseless_scan_points_lie_on_the_surface():
    wp = workpieces.get("test_object")
    exact = dataclasses.replace(SENSORS["rgbd"], noise_sigma_m=0.0)
    scan = wp.scan(exact, seed=0)
    assert np.max(_distance_to_mesh(wp, scan.points)) < 1e-5


@pytest.mark.parametrize("name", workpieces.names())
def test_region_mask_of_scanned_points_agrees_with_the_scan_labels(name):
    wp = workpieces.get(name)
    scan = _scan(name)
    for region in wp.regions:
        agree = np.mean(wp.region_mask(scan.points, region) == scan.mask(region))
        assert agree >= 0.98, (region, agree)


def test_scans_are_deterministic_per_seed_and_differ_between_seeds():
    wp = workpieces.get("test_object")
    a, b, c = wp.scan("rgbd", seed=7), wp.scan("rgbd", seed=7), wp.scan("rgbd", seed=8)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.region, b.region)
    assert a.points.shape != c.points.shape or not np.array_equal(a.points, c.points)


def test_outliers_make_up_the_requested_fraction_inside_the_bounding_box():
    wp = workpieces.get("test_object")
    scan = wp.scan("hmd", seed=1, outlier_fraction=0.1)
    assert scan.is_outlier.mean() == pytest.approx(0.1, abs=1.0 / len(scan.points))
    lo, hi = wp.bounds()
    out = scan.points[scan.is_outlier]
    assert np.all((out >= lo) & (out <= hi))
    assert set(scan.region[scan.is_outlier]) == {""}
    assert set(scan.labels()[scan.is_outlier]) == {"other"}
    np.testing.assert_allclose(np.linalg.norm(scan.normals, axis=1), 1.0, atol=1e-9)


def test_several_viewpoints_see_more_faces():
    wp = workpieces.get("box")
    views = (
        Viewpoint((0.0, -0.7, 1.55), (0.0, 0.0, 0.45)),
        Viewpoint((0.0, 0.7, 1.55), (0.0, 0.0, 0.45)),
    )
    scan = wp.scan("hmd", viewpoints=views, seed=0)
    assert np.any(scan.normals[:, 1] > 0.5) and np.any(scan.normals[:, 1] < -0.5)
    assert set(np.unique(scan.view)) == {0, 1}


def test_scan_labels_follow_the_target():
    scan = _scan("chair")
    lab = scan.labels()
    np.testing.assert_array_equal(lab == "target", scan.mask("seat_area"))
    np.testing.assert_array_equal(scan.labels("seat") == "target", scan.mask("seat"))


def test_unknown_sensor_lists_the_profiles():
    with pytest.raises(WorkpieceError, match=r"unknown sensor 'lidar'; known: rgbd, hmd"):
        workpieces.get("box").scan("lidar")


def test_outlier_fraction_of_one_is_rejected():
    with pytest.raises(
        WorkpieceError, match=r"scan: outlier_fraction must be in \[0, 1\); got 1.0"
    ):
        workpieces.get("box").scan("hmd", outlier_fraction=1.0)


def test_viewpoint_rejects_up_parallel_to_the_view():
    with pytest.raises(
        WorkpieceError, match=r"viewpoint up \(0.0, 0.0, 1.0\) must not be parallel"
    ):
        Viewpoint((0.0, 0.0, 1.0), (0.0, 0.0, 0.0))


def test_viewpoints_must_be_viewpoints():
    with pytest.raises(
        WorkpieceError, match=r"viewpoints must be a Viewpoint or a non-empty sequence"
    ):
        workpieces.get("box").scan("hmd", viewpoints=[(0, 0, 1)])  # type: ignore[list-item]


def test_sensor_profile_rejects_negative_noise():
    with pytest.raises(WorkpieceError, match=r"sensor 'x': noise_sigma_m must be >= 0; got -1"):
        SensorProfile("x", 10, 10, 60.0, -1)


def test_sensor_profile_spacing_grows_with_distance():
    rgbd = SENSORS["rgbd"]
    assert rgbd.spacing_at(1.0) == pytest.approx(2 * np.tan(np.radians(69.0 / 2)) / 640)
    assert SENSORS["hmd"].spacing_at(0.5) == pytest.approx(0.0175)


def test_a_viewpoint_looking_away_is_reported():
    away = Viewpoint((0.0, 0.0, 1.0), (0.0, 0.0, 2.0), up=(0.0, 1.0, 0.0))
    with pytest.raises(
        WorkpieceError, match=r"scan of workpiece 'box': no ray hit it within 3.0 m"
    ):
        workpieces.get("box").scan("rgbd", viewpoints=away)


def _seen_fraction(wp, scan, region: str, within_m: float = 0.006) -> float:
    """Share of exact surface samples of `region` with a scan point within `within_m`."""
    truth = wp.sample_surface(0.003, seed=1)
    d, _ = cKDTree(scan.points).query(truth.points[truth.mask(region)])
    return float(np.mean(d < within_m))


def test_the_test_objects_merged_scan_sees_every_target_region_whole():
    # From the front alone the block shades a strip of the slope; the default scan merges a
    # second, nearly overhead view (a camera moved over the part).
    wp = workpieces.get("test_object")
    assert len(wp.viewpoints) >= 2
    front = wp.scan("rgbd", viewpoints=wp.viewpoints[0], seed=0)
    assert _seen_fraction(wp, front, "slope") < 0.93
    merged = _scan("test_object")
    for region in wp.targets:
        assert _seen_fraction(wp, merged, region) > 0.995, region


def test_a_view_repeated_adds_no_point_to_the_merged_scan():
    # The merge keeps a later view's hit only farther than its point spacing from the cloud:
    # the same view twice is the same scan (same seed, same noise).
    vp = workpieces.get("box").viewpoints[0]
    once = workpieces.get("box").scan("rgbd", viewpoints=vp, seed=3)
    twice = workpieces.get("box").scan("rgbd", viewpoints=(vp, vp), seed=3)
    np.testing.assert_array_equal(twice.points, once.points)
    assert set(np.unique(twice.view)) == {0}


def test_merged_views_keep_one_views_density_where_both_see():
    # The block's flat top faces both test-object views; merged, it holds about as many points
    # as from the first view alone (not twice as many), and each view alone would give a
    # similar count.
    wp = workpieces.get("test_object")
    first, second = (
        int(wp.scan("rgbd", viewpoints=v, seed=0).mask("flat_top").sum()) for v in wp.viewpoints
    )
    merged = int(_scan("test_object").mask("flat_top").sum())
    assert 0.5 < second / first < 2.0
    assert first <= merged <= 1.1 * first
