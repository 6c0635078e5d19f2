"""A contour pass along a wall: the strip the pass ends leave where the room is held by a wall.

The test object's freeform part meets the ramp's wall: the room for the pad centre ends
r + the walls' clearance c from the wall's estimated edge (`planning.walls.wall_keep_out`), so
the pass ends leave, between neighbouring ends, scallops in the outer tenth of the pad's
reach, and the estimated edge frays toward the region by the scan's noise. Only a pass along
the room's boundary reaches them (freeform: 1-2 % of the target).
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import box

from planning.fill import contour_passes, footprints, trace_footprints
from planning.room import Room
from planning.walls import wall_keep_out

R = 0.025  # the detail pad
C = 0.003  # planning.WALL_CLEARANCE_M
L, W = 0.10, 0.19  # the target: the wall along x = 0, passes along x
E = 0.022  # the outer lines this far in from the rims y = 0 and y = W
LINES = np.linspace(E, W - E, 6)  # 29.2 mm apart (the freeform part: 28-29 mm)


def _layout(seed: int) -> tuple[dict[float, list[tuple[float, float]]], object, Room]:
    """Passes along x whose ends the wall's keep-out holds; the edge estimate frays toward the
    region by |N(0, 1 mm)| (edge points 1 mm apart along the wall)."""
    rng = np.random.default_rng(seed)
    y = np.arange(-0.03, W + 0.03, 0.001)
    edge = np.column_stack([np.abs(rng.normal(0.0, 0.001, len(y))), y])
    target = box(0.0, 0.0, L, W)
    # toward x = L the room runs past the target (an open end, not under test)
    strict = box(0.0, E, L + 0.02, W - E).difference(wall_keep_out(edge, R + C, target.bounds))
    room = Room(strict=strict, soft=strict)
    rows = {float(v): room.segments(float(v), -1.0, 1.0) for v in LINES}
    return rows, target, room


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_contour_pass_runs_along_the_wall_between_the_outer_pass_ends(seed):
    rows, target, room = _layout(seed)
    along = [
        np.asarray(c)
        for c in contour_passes(rows, target, room, R)
        if np.ptp(np.asarray(c)[:, 1]) > 0.05
    ]
    assert len(along) == 1  # one pass, not a piece per scallop
    c = along[0]
    by_wall = c[c[:, 0] < R + C + 0.006]
    assert by_wall[:, 1].min() <= LINES[0] + 1e-3
    assert by_wall[:, 1].max() >= LINES[-1] - 1e-3


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_passes_leave_by_the_wall_only_what_no_pad_in_the_room_reaches(seed):
    rows, target, room = _layout(seed)
    swept = footprints(rows, R).union(trace_footprints(contour_passes(rows, target, room, R), R))
    band = box(0.0, LINES[0], L, LINES[-1])
    left = target.difference(swept).intersection(band)
    # independent of the planner: what no pad centred in the room reaches
    unreachable = target.difference(room.strict.buffer(R, quad_segs=32)).intersection(band)
    bare = target.difference(footprints(rows, R)).intersection(band)
    assert bare.area > 1.3 * unreachable.area  # the scallops between the ends
    # the contour runs 0.02 r inside the room's boundary (CONTOUR_SIMPLIFY_RADII): at most
    # that strip along the wall's length more is left
    slack = 0.02 * R * (LINES[-1] - LINES[0])
    assert left.area <= unreachable.area + 1.5 * slack
    assert shapely.area(left) >= unreachable.area - 1e-7
