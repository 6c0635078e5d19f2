"""Moves into the strict room's corners beyond the outer lines' ends (session 8): where the
rim inset measured on the surface runs askew to the raster lines, the straight outer line
sits where the strict room is whole along it, and the corner beyond its end was unsanded
(the freeform part, where the ramp's wall meets the open rims)."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from planning.fill import footprints
from planning.passes import corner_moves, order_segments, plan_rows
from planning.region import Region2D

R, V, SPACING = 0.025, 0.005, 0.04
X0, Y0, X1, Y1 = -0.07, -0.065, 0.07, 0.065  # the region, plane frame = rectangle frame
SKEW = 0.004  # the strict room's lower edge is this much lower at x_lo than at x_hi


def _room(inset: float) -> Polygon:
    """The rim inset of a tilted rim, measured on the surface (a stand-in): the plane's inset,
    but the lower side runs askew, SKEW lower at the left end than at the right."""
    xl, xr, yt = X0 + inset, X1 - inset, Y1 - inset
    return Polygon([(xl, Y0 + inset - SKEW), (xr, Y0 + inset), (xr, yt), (xl, yt)])


def _plan():  # type: ignore[no-untyped-def]
    region = Region2D(outer=shapely.box(X0, Y0, X1, Y1), holes=())
    a, w = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    return plan_rows(region, a, w, R, SPACING, None, V, surface_room=_room), a, w


def test_the_tour_starts_in_the_skewed_corner() -> None:
    """The lowest line ends at the strict room's left side (x = X0 + e), above the askew lower
    edge; the strict room's corner is (X0 + e, Y0 + e - SKEW): the tour starts there, moves
    in contact (rank -1) to the line's end and only then runs the line."""
    plan, a, w = _plan()
    e = R - V
    corner = (X0 + e, Y0 + e - SKEW)
    low = min(plan.regular)
    assert low > corner[1] + 1e-3  # the line sits inside: the corner needs a move
    assert abs(plan.rows[low][0][0] - corner[0]) < 1e-6  # the line's end: the left side
    _, ranks, rect = order_segments(
        plan.rows,
        a,
        w,
        plan.regular,
        plan.contours,
        plan.end_links,
        corners=plan.corners,
        detours=plan.detours,
    )
    reached = min(float(np.hypot(p[0] - corner[0], p[1] - corner[1])) for seg in rect for p in seg)
    assert reached < 1e-6
    at = [i for i, seg in enumerate(rect) if np.hypot(*np.subtract(seg[0], corner)) < 1e-6]
    assert at == [0] and ranks[0] == -1  # the tour starts there, with a move, not a pass
    # the passes: the same lines as without the corner move
    assert len(plan.regular) == plan.ideal_passes
    assert len(plan.rows) == len(plan.regular)  # no fill passes


def test_corner_moves_on_a_rectangular_room() -> None:
    """Closed form: a rectangular strict room, the outer lines 3 mm inside its lower and upper
    sides: the moves go from each outer line's end straight out to the room's corner."""
    strict = shapely.box(-0.05, -0.045, 0.05, 0.045)
    ys = (-0.042, 0.0, 0.042)
    rows = {y: [(-0.05, 0.05)] for y in ys}
    target = shapely.box(X0, Y0, X1, Y1)
    left = target.difference(footprints(rows, R))
    link_room = strict.buffer(0.005, join_style="mitre")
    moves = corner_moves(rows, ys, left, link_room, strict, R)
    got = sorted((m[0], tuple(np.round(m[-1], 9))) for m in moves)
    want = sorted(
        [
            ((-0.05, -0.042), (-0.05, -0.045)),
            ((0.05, -0.042), (0.05, -0.045)),
            ((-0.05, 0.042), (-0.05, 0.045)),
            ((0.05, 0.042), (0.05, 0.045)),
        ]
    )
    assert got == want
    for m in moves:
        assert strict.buffer(1e-9).covers(LineString(m))


def test_no_corner_move_where_the_line_lies_on_the_room_edge() -> None:
    """The outer lines on the strict room's sides: nothing beyond them, no move."""
    strict = shapely.box(-0.05, -0.045, 0.05, 0.045)
    ys = (-0.045, 0.0, 0.045)
    rows = {y: [(-0.05, 0.05)] for y in ys}
    left = shapely.box(X0, Y0, X1, Y1).difference(footprints(rows, R))
    assert corner_moves(rows, ys, left, strict.buffer(0.005), strict, R) == []


def test_no_corner_move_that_sands_nothing() -> None:
    """Nothing left uncovered by the corners: no move."""
    strict = shapely.box(-0.05, -0.045, 0.05, 0.045)
    ys = (-0.042, 0.0, 0.042)
    rows = {y: [(-0.05, 0.05)] for y in ys}
    assert corner_moves(rows, ys, shapely.Polygon(), strict.buffer(0.005), strict, R) == []


def test_out_and_back_where_the_tour_passes_the_end() -> None:
    """A corner move at an end the tour passes through (a turn) goes out and back there;
    one at the tour's first end starts the tour."""
    rows = {0.0: [(0.0, 1.0)], 0.1: [(0.0, 1.0)]}
    a, w = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    start = ((0.0, 0.0), (0.0, -0.01))  # the tour starts at (0, 0)
    turn = ((1.0, 0.0), (1.0, -0.01))  # the tour turns at (1, 0) to (1, 0.1)
    _, ranks, rect = order_segments(rows, a, w, (0.0, 0.1), corners=(start, turn))
    assert rect[0] == ((0.0, -0.01), (0.0, 0.0))
    assert rect[1] == ((0.0, 0.0), (1.0, 0.0))
    assert rect[2:4] == [((1.0, 0.0), (1.0, -0.01)), ((1.0, -0.01), (1.0, 0.0))]
    assert rect[4] == ((1.0, 0.1), (0.0, 0.1))
    assert ranks == [-1, 0, -1, -1, 1]
