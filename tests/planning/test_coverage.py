"""Coverage metric: closed-form footprints, exact segment distances, tangential measure."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from planning import MOVE_KINDS, Coverage, PlanningError, ToolPath, coverage

R = 0.0625


def _plane_grid(step=0.001, half=(0.5, 0.2)):
    # Offset by 0.37 step so no grid row lies exactly on a footprint edge.
    xs = np.arange(-half[0] + 0.37 * step, half[0], step)
    ys = np.arange(-half[1] + 0.37 * step, half[1], step)
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)]), step**2


def _stadium_area(length, radius):
    return 2 * radius * length + np.pi * radius**2


def _segment_distance(points, a, b):
    ab = b - a
    t = np.clip(((points - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def test_a_straight_pass_covers_a_stadium_in_closed_form():
    pts, area = _plane_grid()
    path = np.array([[-0.3, 0.0, 0.0], [0.3, 0.0, 0.0]])  # only two vertices, 0.6 m apart
    target = pts[:, 0] < 0.0
    cov = coverage(path, pts, target, tool_radius=R, area_per_point_m2=area)
    half = _stadium_area(0.6, R) / 2
    assert isinstance(cov, Coverage)
    assert cov.target_fraction == pytest.approx(half / (0.5 * 0.4), rel=2e-3)
    assert cov.off_target_area_m2 == pytest.approx(half, rel=2e-3)
    # The middle of the segment, far from both vertices, is covered: distance to the polyline.
    mid = np.argmin(np.linalg.norm(pts - [0.0, 0.05, 0.0], axis=1))
    assert cov.covered_mask[mid]


def test_mask_matches_exact_point_to_polyline_distance():
    rng = np.random.default_rng(7)
    vertices = np.column_stack([rng.uniform(-0.4, 0.4, (6, 2)), np.zeros(6)])
    pts = np.column_stack([rng.uniform(-0.5, 0.5, (20_000, 2)), np.zeros(20_000)])
    d = np.min([_segment_distance(pts, a, b) for a, b in itertools.pairwise(vertices)], axis=0)
    cov = coverage(vertices, pts, np.ones(len(pts), bool), tool_radius=R, area_per_point_m2=1e-4)
    clear = np.abs(d - R) > 1e-4  # the densified polyline errs by < R/3200 = 2e-5 m
    assert np.array_equal(cov.covered_mask[clear], (d <= R)[clear])


def test_poses_out_of_contact_do_not_touch():
    pts, area = _plane_grid(step=0.002)
    path = np.array([[-0.3, 0.0, 0.0], [0.0, 0.0, 0.0], [0.3, 0.0, 0.0]])
    flags = np.array([True, False, True])  # two isolated contact poses: two discs
    cov = coverage(
        path, pts, np.ones(len(pts), bool), tool_radius=R, area_per_point_m2=area, in_contact=flags
    )
    covered = cov.covered_mask.sum() * area
    assert covered == pytest.approx(2 * np.pi * R**2, rel=0.01)
    assert not cov.covered_mask[np.argmin(np.linalg.norm(pts, axis=1))]


def test_with_normals_a_pad_riding_above_the_surface_covers_its_full_disc():
    pts, area = _plane_grid(step=0.002)
    normals = np.tile([0.0, 0.0, 1.0], (len(pts), 1))
    h = 0.01
    path = np.array([[-0.3, 0.0, h], [0.3, 0.0, h]])
    everything = np.ones(len(pts), bool)
    tangential = coverage(
        path, pts, everything, tool_radius=R, area_per_point_m2=area, normals=normals
    )
    ball = coverage(path, pts, everything, tool_radius=R, area_per_point_m2=area)
    # Exact expectation on the same grid: in-plane distance to the segment (tangential) <= R,
    # and for the ball the 3-D distance <= R, i.e. in-plane distance <= sqrt(R² - h²).
    planar = _segment_distance(pts, np.array([-0.3, 0, 0.0]), np.array([0.3, 0, 0.0]))
    assert np.array_equal(tangential.covered_mask, planar <= R)
    r_ball = np.sqrt(R**2 - h**2)
    assert np.array_equal(ball.covered_mask, planar <= r_ball)
    assert tangential.covered_mask.sum() * area == pytest.approx(_stadium_area(0.6, R), rel=1e-2)
    assert ball.covered_mask.sum() * area == pytest.approx(_stadium_area(0.6, r_ball), rel=1e-2)
    too_high = coverage(
        path + np.array([0.0, 0.0, 0.03]),
        pts,
        everything,
        tool_radius=R,
        area_per_point_m2=area,
        normals=normals,
        max_depth_m=0.02,
    )
    assert too_high.target_fraction == 0.0


def test_a_tool_path_counts_only_its_contact_moves():
    pts, area = _plane_grid(step=0.002)
    up = np.array([0.0, 0.0, 1.0])
    positions = np.array([[-0.3, 0, 0.05], [-0.3, 0, 0], [0.3, 0, 0], [0.3, 0, 0.05]])
    path = ToolPath(
        positions=positions,
        normals=np.tile(up, (4, 1)),
        tangents=np.array([[0, 0, -1.0], [1, 0, 0], [1, 0, 0], [0, 0, 1.0]]),
        pass_index=np.array([-1, 0, 0, -1]),
        in_contact=np.array([False, True, True, False]),
        move=np.array([MOVE_KINDS.index(m) for m in ("approach", "pass", "pass", "retract")]),
        direction=np.array([1.0, 0.0, 0.0]),
    )
    cov = coverage(path, pts, np.ones(len(pts), bool), tool_radius=R, area_per_point_m2=area)
    planar = _segment_distance(pts, positions[1], positions[2])
    assert np.array_equal(cov.covered_mask, planar <= R)
    assert path.length_m == pytest.approx(0.7)
    assert path.contact_length_m == pytest.approx(0.6)
    assert path.duration_s == pytest.approx(0.7 / 0.05)
    assert cov.to_dict()["target_fraction"] == cov.target_fraction


def test_no_contact_means_no_coverage():
    pts, area = _plane_grid(step=0.01)
    path = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    cov = coverage(
        path,
        pts,
        np.ones(len(pts), bool),
        tool_radius=R,
        area_per_point_m2=area,
        in_contact=np.array([False, False]),
    )
    assert cov.target_fraction == 0.0 and cov.off_target_area_m2 == 0.0


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"tool_radius": 0.0}, "tool_radius must be a finite number > 0; got 0.0"),
        ({"area_per_point_m2": -1.0}, "area_per_point_m2 must be a finite number > 0"),
        ({"sample_points": np.zeros((5, 2))}, r"sample_points must have shape \(N, 3\)"),
        ({"target_mask": np.ones(3, int)}, "target_mask must be a bool array of shape"),
        ({"target_mask": np.zeros(3, bool)}, "target_mask selects no sample"),
        (
            {"path": np.zeros((4, 2))},
            r"path \(a ToolPath or positions\) must have shape \(N, 3\); got \(4, 2\)",
        ),
        ({"path": np.array([[0, 0, 0], [np.nan, 0, 0]])}, r"1 non-finite value \(first at row 1\)"),
        ({"in_contact": np.ones(5, bool)}, r"in_contact must have shape \(2,\)"),
        ({"normals": np.zeros((3, 3))}, "normals has a zero vector at row 0"),
        ({"normals": np.ones((2, 3))}, r"^normals must have shape \(3, 3\); got \(2, 3\)$"),
        (
            {"normals": np.full((3, 3), np.nan)},
            r"^normals must be finite; got 9 non-finite values \(first at row 0\)$",
        ),
        ({"max_depth_m": -0.1}, "max_depth_m must be a finite number >= 0"),
    ],
)
def test_bad_inputs_raise_planning_error(change, message):
    kwargs = {
        "path": np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]),
        "sample_points": np.array([[0.0, 0.0, 0.0], [0.05, 0.01, 0.0], [1.0, 1.0, 0.0]]),
        "target_mask": np.array([True, True, False]),
        "tool_radius": R,
        "area_per_point_m2": 1e-4,
    }
    kwargs.update(change)
    with pytest.raises(PlanningError, match=message):
        coverage(
            kwargs.pop("path"), kwargs.pop("sample_points"), kwargs.pop("target_mask"), **kwargs
        )


def test_sample_points_must_be_finite():
    pts = np.array([[0.0, 0.0, 0.0], [np.inf, 0.0, 0.0]])
    with pytest.raises(
        PlanningError,
        match=r"sample_points must be finite; got 1 non-finite value \(first at row 1\)",
    ):
        coverage(pts, pts, np.array([True, True]), tool_radius=R, area_per_point_m2=1e-4)
