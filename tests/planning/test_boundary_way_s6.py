"""A move along a finely contoured room boundary (planning.passes.along_boundary).

The walls' exact keep-out is a 0.5 mm level set (planning.walls.wall_keep_out), so the room's
boundary has a vertex every 0.5 mm. Before the fix a turn along it kept them all and each
became a pose (freeform seed 0: 213 poses 0.02-0.5 mm apart; the feed in contact fell to
0.036 m/s and validation failed joint_speed on 11 of 20 seeds of bench_pipeline)."""

from __future__ import annotations

import numpy as np
from shapely.geometry import LineString, Point, box

from planning.passes import BOUNDARY_SIMPLIFY_M, along_boundary

R_TOOL = 0.025
DENT_R, DENT_Y = 0.03, -0.025  # a disc cut from the bottom edge: a 5 mm dent, 33 mm wide


def _room():
    # the disc sampled every ~0.5 mm, as the level set's vertices
    quad = int(np.ceil(2 * np.pi * DENT_R / 0.0005 / 4))
    return box(-0.1, 0.0, 0.1, 0.1).difference(Point(0.0, DENT_Y).buffer(DENT_R, quad_segs=quad))


def test_a_turn_round_a_finely_sampled_bend_has_no_sub_millimetre_steps() -> None:
    room = _room()
    a, b = (-0.03, 0.0), (0.03, 0.0)
    assert not room.buffer(1e-7).covers(LineString([a, b]))  # the straight way leaves it
    chain = along_boundary(room, a, b, R_TOOL)
    assert chain is not None
    xy = np.asarray(chain)
    assert tuple(xy[0]) == a and tuple(xy[-1]) == b
    steps = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    assert steps.min() > 0.001  # was 0.5 mm: every vertex of the arc
    # it follows the bend: out of the dent's disc but by at most the simplification
    r = np.hypot(xy[:, 0], xy[:, 1] - DENT_Y)
    arc = np.abs(xy[:, 0]) < 0.016
    assert (r[arc] >= DENT_R - 1e-9).all() and (r[arc] < DENT_R + 0.001).all()
    assert room.buffer(BOUNDARY_SIMPLIFY_M + 1e-9).covers(LineString(xy))
    # the chords between its vertices cut the bend by at most BOUNDARY_SIMPLIFY_M
    mid = 0.5 * (xy[1:] + xy[:-1])
    r_mid = np.hypot(mid[:, 0], mid[:, 1] - DENT_Y)
    assert (r_mid >= DENT_R - BOUNDARY_SIMPLIFY_M - 1e-9).all()
