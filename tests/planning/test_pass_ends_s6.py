"""Scallops between pass ends (session 6, issue 7): where the boustrophedon does not turn
between two neighbouring pass ends, their footprints must still meet at the outline."""

from __future__ import annotations

import numpy as np
import pytest

from planning import MOVE_KINDS, coverage, raster_path
from planning.passes import end_reach

R = 0.0625
OVERLAP = 0.2
V = R * OVERLAP  # edge overrun
E = R - V  # the strict inset from the outline
EDGE = R - V / 2  # the edge lines' inset across the passes


def test_end_reach_is_where_two_discs_gap_apart_meet_on_a_line() -> None:
    # two discs of radius 5 whose centres are 6 apart meet 4 from the line joining them
    # (3-4-5 triangle); 10 or more apart they never meet
    assert end_reach(5.0, 6.0) == pytest.approx(4.0)
    assert end_reach(5.0, 10.0) == 0.0
    assert end_reach(5.0, 0.0) == pytest.approx(5.0)


def _rectangle(length: float, width: float, geom):
    pts, area = geom.grid_samples((-length / 2, -width / 2), (length / 2, width / 2), 0.004)
    path = raster_path(pts, boundary=[geom.rectangle_loop(length, width)], overlap=OVERLAP)
    return pts, area, path


def test_pass_ends_come_out_until_the_footprints_of_neighbouring_ends_meet(geom) -> None:
    # Three lines across 0.2845 m: 2 x 56.25 mm edge insets, two gaps of 86 mm (the box top's).
    # With the ends e = 50 mm from the outline, the footprints of two ends 86 mm apart leave a
    # scallop at the outline between them (sqrt(50² + 43²) = 65.9 mm > R); the ends now stop
    # sqrt(R² - 43²) = 45.4 mm from it, where the two discs meet on the outline.
    length, width = 0.6, 2 * EDGE + 0.172
    pts, area, path = _rectangle(length, width, geom)
    m = path.metrics
    assert (m.n_passes, m.n_fill_passes, m.repeated_lines) == (3, 0, 0)
    assert m.gap_min_m == pytest.approx(0.086) and m.gap_max_m == pytest.approx(0.086)
    d = np.sqrt(R**2 - 0.043**2)
    on_pass = path.move == MOVE_KINDS.index("pass")
    for i in range(path.n_passes):
        x = path.positions[on_pass & (path.pass_index == i), 0]
        assert x.min() == pytest.approx(-length / 2 + d, abs=1e-9)
        assert x.max() == pytest.approx(length / 2 - d, abs=1e-9)
    # Points 1 mm inside both short sides, half-way between neighbouring lines: the middle of
    # each scallop; with the ends at e, the two ends no turn joins left them (and the corners
    # of such a pair) unsanded.
    ys = np.sort(np.unique(np.round(path.positions[on_pass, 1], 9)))
    mids = 0.5 * (ys[:-1] + ys[1:])
    probe = np.array([[s * (length / 2 - 0.001), y, 0.0] for s in (-1.0, 1.0) for y in mids])
    cov = coverage(path, probe, np.ones(len(probe), bool), tool_radius=R, area_per_point_m2=area)
    assert cov.covered_mask.all()
    # ... and the whole rectangle is sanded but its four corners (the quarter-discs' corners)
    full = coverage(path, pts, np.ones(len(pts), bool), tool_radius=R, area_per_point_m2=area)
    corner = np.sqrt((EDGE - 0.0) ** 2 + d**2)  # a corner's distance from the nearest end
    assert corner > R
    left = pts[~full.covered_mask]
    far = np.hypot(np.abs(left[:, 0]) - (length / 2 - d), np.abs(left[:, 1]) - (width / 2 - EDGE))
    assert (far > R - 0.004).all()  # every point left lies beyond R of an end: the corners


def test_ends_stay_inside_the_soft_room_where_the_discs_cannot_meet(geom) -> None:
    # gaps of 100 mm (the nominal spacing): the discs would meet only 37.5 mm from the outline,
    # beyond the soft room's R - 1.5 v = 43.75 mm: the ends stop there
    length, width = 0.6, 2 * EDGE + 0.2
    _, _, path = _rectangle(length, width, geom)
    assert path.metrics.gap_max_m == pytest.approx(0.1)
    x = path.positions[path.move == MOVE_KINDS.index("pass"), 0]
    assert x.min() == pytest.approx(-length / 2 + (R - 1.5 * V), abs=1e-9)


def test_ends_do_not_move_where_neighbouring_discs_already_meet(geom) -> None:
    # gaps of 60 mm: sqrt(R² - 30²) = 54.8 mm > e, the ends stay e from the outline
    length, width = 0.6, 2 * EDGE + 0.12
    _, _, path = _rectangle(length, width, geom)
    assert path.metrics.gap_max_m == pytest.approx(0.06)
    x = path.positions[path.move == MOVE_KINDS.index("pass"), 0]
    assert x.min() == pytest.approx(-length / 2 + E, abs=1e-9)
    assert x.max() == pytest.approx(length / 2 - E, abs=1e-9)


def test_the_first_and_last_pair_of_ends_no_turn_joins_start_and_end_the_tour(geom) -> None:
    # No overrun (v = 0): the ends stay R from the outline and cannot come out, so every pair
    # of ends no turn joins leaves a scallop. Four lines: the turns join R(0,1), L(1,2), R(2,3);
    # the moves along L(0,1) and L(2,3) start and end the tour (no travel added); R(1,2) would
    # cost a step there and back and is left out.
    length, width = 0.6, 2 * R + 3 * 0.09
    pts, area = geom.grid_samples((-length / 2, -width / 2), (length / 2, width / 2), 0.004)
    path = raster_path(
        pts, boundary=[geom.rectangle_loop(length, width)], overlap=OVERLAP, edge_overrun_m=0.0
    )
    m = path.metrics
    assert (m.n_passes, m.n_fill_passes, m.repeated_lines, m.n_lifts) == (4, 0, 0, 0)
    on_pass = path.move == MOVE_KINDS.index("pass")
    ys = np.sort(np.unique(np.round(path.positions[on_pass, 1], 9)))
    np.testing.assert_allclose(np.diff(ys), np.diff(ys)[0], atol=1e-9)  # even (Room.span: ~0.09)
    mids = 0.5 * (ys[:-1] + ys[1:])
    x_in = length / 2 - 0.001

    def covered(points):
        p = np.array(points, dtype=float)
        return coverage(path, p, np.ones(len(p), bool), tool_radius=R, area_per_point_m2=area)

    left = covered([[-x_in, y, 0.0] for y in mids]).covered_mask
    right = covered([[x_in, y, 0.0] for y in mids]).covered_mask
    assert left.tolist() == [True, True, True]
    assert right.tolist() == [True, False, True]  # R(1,2): no move there without a detour
    # the two moves are the path's first and last in contact, along the left end (x = -L/2 + R)
    contact = np.flatnonzero(path.in_contact)
    first, last = path.move[contact[0]], path.move[contact[-1]]
    assert first == last == MOVE_KINDS.index("transition")
    moves = path.in_contact & (path.move == MOVE_KINDS.index("transition"))
    assert (path.pass_index[moves] == -1).all()
    ends = path.positions[moves & (path.positions[:, 0] < 0), 0]
    np.testing.assert_allclose(ends, -length / 2 + R, atol=1e-9)
    # each pass is one straight run along x, none crosses another
    for i in range(path.n_passes):
        y = path.positions[on_pass & (path.pass_index == i), 1]
        assert np.ptp(y) < 1e-9


def test_a_turn_the_straight_way_would_lift_runs_along_the_room_boundary(geom) -> None:
    # No overrun (v = 0: the ends stay R from the outline, x = -0.2375). A keep-out point 2 mm
    # outside the left side, half-way between lines 1 and 2: the room keeps R + 6 mm from it,
    # so the straight turn between those lines' left ends comes 64.5 mm from it and lifted,
    # leaving the scallop between the ends; the turn now follows the room's boundary round
    # the point, on the surface, every pose at least R + 6 mm away.
    length, width = 0.6, 2 * R + 3 * 0.086
    pts, area = geom.grid_samples((-length / 2, -width / 2), (length / 2, width / 2), 0.004)
    point = np.array([-length / 2 - 0.002, 0.0, 0.0])
    path = raster_path(
        pts,
        boundary=[geom.rectangle_loop(length, width)],
        overlap=OVERLAP,
        edge_overrun_m=0.0,
        keep_out=point[None, :],
    )
    m = path.metrics
    assert (m.n_passes, m.n_fill_passes, m.repeated_lines, m.n_lifts) == (4, 0, 0, 0)
    on_pass = path.move == MOVE_KINDS.index("pass")
    ys = np.sort(np.unique(np.round(path.positions[on_pass, 1], 9)))
    assert abs(0.5 * (ys[1] + ys[2])) < 1e-9  # the point lies half-way between lines 1 and 2
    assert path.positions[on_pass, 0].min() == pytest.approx(-length / 2 + R, abs=1e-9)
    turn = path.in_contact & (path.move == MOVE_KINDS.index("transition"))
    near = turn & (path.positions[:, 0] < 0) & (path.positions[:, 1] > ys[1] + 1e-6)
    near &= path.positions[:, 1] < ys[2] - 1e-6
    assert near.sum() >= 3
    d = np.linalg.norm(path.positions[near, :2] - point[:2], axis=1)
    assert d.min() >= R + 0.006 - 1e-6
    assert path.positions[near, 0].max() > -length / 2 + R + 0.003  # round the point
    # the scallop between the two ends, 1 mm inside the outline a quarter of the gap from
    # each end, is sanded (its distance from the nearer end: hypot(R - 1 mm, gap / 4) > R)
    q = 0.25 * (ys[2] - ys[1])
    probe = np.array([[-length / 2 + 0.001, ys[1] + q, 0.0], [-length / 2 + 0.001, ys[2] - q, 0.0]])
    assert np.hypot(R - 0.001, q) > R
    cov = coverage(path, probe, np.ones(2, bool), tool_radius=R, area_per_point_m2=area)
    assert cov.covered_mask.all()
