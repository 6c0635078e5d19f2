"""Minimum-area rectangle: closed-form rectangles, shapely as reference, canonical long axis."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import PlanningError, Rectangle, canonical_sign, min_area_rectangle


def _rot(theta: float) -> np.ndarray:
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def _rect_points(length: float, width: float, theta: float, center, rng, n_inside=200):
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * [length / 2, width / 2]
    inside = rng.uniform([-length / 2, -width / 2], [length / 2, width / 2], size=(n_inside, 2))
    return np.concatenate([corners, inside]) @ _rot(theta).T + center


@pytest.mark.parametrize("theta_deg", [0.0, 17.0, 45.0, 90.0, 123.0, -60.0])
def test_rotated_rectangle_is_recovered_in_closed_form(theta_deg):
    rng = np.random.default_rng(1)
    theta = np.deg2rad(theta_deg)
    pts = _rect_points(0.8, 0.3, theta, np.array([2.0, -1.0]), rng)
    rect = min_area_rectangle(pts)
    assert rect.extents == pytest.approx([0.8, 0.3], abs=1e-9)
    assert rect.area == pytest.approx(0.24, abs=1e-9)
    assert rect.center == pytest.approx([2.0, -1.0], abs=1e-9)
    expected_long = canonical_sign(np.array([np.cos(theta), np.sin(theta)]))
    assert rect.axes[0] == pytest.approx(expected_long, abs=1e-9)
    assert rect.axes[1] == pytest.approx([-rect.axes[0][1], rect.axes[0][0]], abs=1e-12)
    assert not rect.near_square


def test_corners_enclose_the_points():
    rng = np.random.default_rng(2)
    pts = rng.normal(size=(300, 2)) * [1.0, 0.2] @ _rot(0.4).T
    rect = min_area_rectangle(pts)
    poly = shapely.Polygon(rect.corners()).buffer(1e-9)
    assert all(poly.covers(shapely.Point(p)) for p in pts)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(3, 60),
    sx=st.floats(0.05, 3.0),
    sy=st.floats(0.05, 3.0),
)
def test_area_matches_shapely_minimum_rotated_rectangle(seed, n, sx, sy):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 1, size=(n, 2)) * [sx, sy] @ _rot(rng.uniform(0, np.pi)).T
    if np.linalg.matrix_rank(pts - pts.mean(axis=0), tol=1e-9) < 2:
        return
    ref = shapely.minimum_rotated_rectangle(shapely.MultiPoint(pts)).area
    assert min_area_rectangle(pts).area == pytest.approx(ref, rel=1e-7, abs=1e-12)


def test_result_does_not_depend_on_point_order():
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(500, 2)) * [0.5, 0.2] @ _rot(1.1).T
    a = min_area_rectangle(pts)
    b = min_area_rectangle(pts[rng.permutation(len(pts))])
    for x, y in ((a.center, b.center), (a.axes, b.axes), (a.extents, b.extents)):
        assert np.allclose(x, y, atol=1e-12)


def test_near_square_takes_the_side_closest_to_the_preferred_axis():
    # 1.00 x 0.99: within 2 %; the long side is along (cos 20°, sin 20°).
    theta = np.deg2rad(20.0)
    pts = _rect_points(1.0, 0.99, theta, np.zeros(2), np.random.default_rng(4), n_inside=0)
    long_side = np.array([np.cos(theta), np.sin(theta)])
    short_side = np.array([-np.sin(theta), np.cos(theta)])
    rect = min_area_rectangle(pts, prefer=short_side)
    assert rect.near_square
    assert rect.axes[0] == pytest.approx(canonical_sign(short_side), abs=1e-9)
    assert rect.extents == pytest.approx([0.99, 1.0], abs=1e-9)
    assert min_area_rectangle(pts, prefer=long_side).axes[0] == pytest.approx(long_side, abs=1e-9)
    # Outside the tolerance the longer side always wins.
    strict = min_area_rectangle(pts, near_square_tol=0.005, prefer=short_side)
    assert strict.axes[0] == pytest.approx(long_side, abs=1e-9)


def test_square_default_rule_prefers_world_x_then_is_deterministic():
    # An exact square has isotropic spread: the rule falls back to +x.
    pts = _rect_points(0.5, 0.5, np.deg2rad(10.0), np.zeros(2), np.random.default_rng(5), 0)
    rect = min_area_rectangle(pts)
    assert rect.axes[0] == pytest.approx([np.cos(np.deg2rad(10)), np.sin(np.deg2rad(10))])
    # At 45° both sides are equally close to +x: the tie goes to the larger y component.
    diamond = _rect_points(0.5, 0.5, np.deg2rad(45.0), np.zeros(2), np.random.default_rng(6), 0)
    for perm in (np.arange(4), np.array([2, 0, 3, 1])):
        rect = min_area_rectangle(diamond[perm])
        assert rect.axes[0] == pytest.approx([np.sqrt(0.5), np.sqrt(0.5)], abs=1e-9)


def test_canonical_sign_makes_the_largest_component_positive():
    assert canonical_sign(np.array([0.1, -0.9, 0.2])) == pytest.approx([-0.1, 0.9, -0.2])
    assert canonical_sign(np.array([-0.5, 0.5])) == pytest.approx([0.5, -0.5])


@pytest.mark.parametrize(
    ("points", "message"),
    [
        (np.zeros((5, 3)), r"points_2d must have shape \(N, 2\); got \(5, 3\)"),
        (np.array([[0.0, 0.0], [1.0, 1.0]]), "^points_2d must contain at least 3 points; got 2$"),
        (np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]), "collinear"),
        (np.array([[0.0, 0.0], [1.0, np.nan], [2.0, 1.0]]), "row 1"),
    ],
)
def test_bad_points_raise_planning_error(points, message):
    with pytest.raises(PlanningError, match=message):
        min_area_rectangle(points)


def test_bad_prefer_and_tolerance_raise():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    with pytest.raises(PlanningError, match="prefer must be a finite non-zero 2-vector"):
        min_area_rectangle(pts, prefer=[0.0, 0.0])
    with pytest.raises(PlanningError, match=r"near_square_tol must be in \[0, 1\)"):
        min_area_rectangle(pts, near_square_tol=1.5)


def test_rectangle_is_a_frozen_dataclass():
    rect = min_area_rectangle(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]))
    assert isinstance(rect, Rectangle)
    with pytest.raises(AttributeError):
        rect.center = np.zeros(2)  # type: ignore[misc]
