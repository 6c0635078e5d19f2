"""A turn between two pass ends round a finely contoured bend of the room (session 7, issue 7).

`along_boundary` simplifies a way along the walls' 0.5 mm level set by BOUNDARY_SIMPLIFY_M,
so it cuts a concave bend of the room by up to that. `end_links` checked the way against the
link room, whose boundary the same wall keep-out bounds, and refused it: the turn lifted. On
the test object's freeform part 15 of 20 sampled seeds lifted once beside the ramp (each path
0.09 m longer than the other five: 0.66-0.72 m against 0.47-0.58 m). And a turn whose move
sanded less than END_LINK_MIN_FOOTPRINT_FRACTION of a footprint got no end link at all and
lifted too (seed 16): `turn_links` makes it."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon, box

from planning.passes import BOUNDARY_SIMPLIFY_M, end_links, order_segments, turn_links

R_TOOL = 0.025
DENT_R, DENT_X = 0.03, -0.125  # a disc cut from the left edge x = -0.1: a 5 mm dent
ROW_Y = 0.02  # two lines at +-ROW_Y, their left ends on the edge beside the dent


def _room(side: float = 1.0):
    # the disc sampled every ~0.5 mm, as the walls' level set's vertices; side -1: the dent
    # in the right edge
    quad = int(np.ceil(2 * np.pi * DENT_R / 0.0005 / 4))
    disc = Point(side * DENT_X, 0.0).buffer(DENT_R, quad_segs=quad)
    return box(-0.1, -0.1, 0.1, 0.1).difference(disc)


def _way_length() -> float:
    """Two straight pieces along the edge and the dent's arc between them."""
    half = np.arccos((-0.1 - DENT_X) / DENT_R)
    return float(2 * (ROW_Y - DENT_R * np.sin(half)) + 2 * half * DENT_R)


def test_a_turn_round_a_contoured_bend_stays_in_contact() -> None:
    room = _room()
    rows = {-ROW_Y: [(-0.1, 0.1)], ROW_Y: [(-0.1, 0.1)]}
    a, b = (-0.1, -ROW_Y), (-0.1, ROW_Y)
    assert not room.buffer(1e-7).covers(LineString([a, b]))  # the straight turn leaves it
    # the strip beside the dent that the two end discs leave (what the turn sands)
    uncovered = box(-0.1, -ROW_Y, -0.07, ROW_Y).difference(
        Point(-0.1, -ROW_Y).buffer(R_TOOL).union(Point(-0.1, ROW_Y).buffer(R_TOOL))
    )
    links = end_links(rows, (-ROW_Y, ROW_Y), uncovered, room.buffer(1e-7), room, R_TOOL)
    assert len(links) == 1  # the left pair; the right ends join straight (and sand nothing)
    xy = np.asarray(links[0])
    assert {tuple(xy[0]), tuple(xy[-1])} == {a, b}
    # it runs round the dent: out of the dent's disc, cutting the bend by at most the
    # simplification; as long as the closed-form way (two straight pieces and the arc)
    r = np.hypot(xy[:, 0] - DENT_X, xy[:, 1])
    assert (r >= DENT_R - 1e-5).all()  # (where the disc's polygon meets the edge: a chord)
    assert room.buffer(BOUNDARY_SIMPLIFY_M + 1e-9).covers(LineString(xy))
    assert LineString(xy).length == pytest.approx(_way_length(), abs=2e-4)


def test_a_turn_round_the_bend_that_sands_nothing_new_is_made_too() -> None:
    # the dent in the right edge, where the boustrophedon turns from the first line (run
    # left to right) into the second; nothing is left uncovered, so no end link
    room = _room(side=-1.0)
    rows = {-ROW_Y: [(-0.1, 0.1)], ROW_Y: [(-0.1, 0.1)]}
    regular = (-ROW_Y, ROW_Y)
    link_room = room.buffer(1e-7)
    assert end_links(rows, regular, Polygon(), link_room, room, R_TOOL) == []
    turns = turn_links(rows, regular, link_room, room, R_TOOL)
    assert len(turns) == 1  # the right pair; the left ends join straight
    assert {turns[0][0], turns[0][-1]} == {(0.1, -ROW_Y), (0.1, ROW_Y)}
    assert LineString(turns[0]).length == pytest.approx(_way_length(), abs=2e-4)
    # the tour takes it as the turn: the segments join end to start, in contact
    _, seg_pass, seg_rect = order_segments(
        rows, np.array([1.0, 0.0]), np.array([0.0, 1.0]), regular, detours=tuple(turns)
    )
    assert seg_pass[0] == 0 and seg_pass[-1] == 1 and set(seg_pass[1:-1]) == {-1}
    assert all(p[1] == q[0] for p, q in pairwise(seg_rect))
    assert seg_rect[0][1] == (0.1, -ROW_Y) and seg_rect[-1][0] == (0.1, ROW_Y)
