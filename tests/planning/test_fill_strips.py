"""Fill passes over strips the regular raster leaves uncovered next to keep-out areas."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from planning.fill import FILL_MIN_GAIN_FRACTION, fill_rows, footprints
from planning.room import Room

R = 0.0625


def _room(geom: shapely.Geometry) -> Room:
    return Room(strict=geom, soft=geom)


def test_a_fill_pass_runs_only_along_the_strip_it_covers():
    # A regular row at y = 0 covers y <= R; a 10 cm strip above it (x 0.1-0.2) stays
    # uncovered and the room ends at y = 0.03 (a keep-out area above). The fill at the room's
    # edge covers the strip whole from x = 0.1 to 0.2: a pad centre outside that range is
    # farther from every point of the strip than the pass's end (before: R beyond each end).
    target = shapely.union(shapely.box(0, 0, 0.3, R), shapely.box(0.1, R, 0.2, R + 0.02))
    rows = {0.0: [(0.0, 0.3)]}
    fill_rows(rows, target, _room(shapely.box(0, -0.05, 0.3, 0.03)), R)
    # Any line from y = 0.02 (its footprint reaches the strip's top) to the room's edge does.
    assert len(rows) == 2 and 0.02 - 1e-9 <= max(rows) <= 0.03 + 1e-9
    (seg,) = rows[max(rows)]
    assert seg == pytest.approx((0.1, 0.2), abs=1e-9)
    assert target.difference(footprints(rows, R)).area < 1e-7


def test_the_fill_line_is_the_best_through_the_room_not_the_one_nearest_the_centroid():
    # The strip y in [R, R + 2 cm] over x 0-0.3; the room is y <= 0.03 with a 2 cm wide tower
    # up to y = 0.07 at x 0.14-0.16. The line nearest the strip's centroid runs through the
    # tower only (2 cm long, a third of the strip); the line along the room's edge (y 0.02-0.03)
    # covers it all in one pass.
    target = shapely.box(0, 0, 0.3, R + 0.02)
    room = shapely.union(shapely.box(0, -0.05, 0.3, 0.03), shapely.box(0.14, 0.03, 0.16, 0.07))
    rows = {0.0: [(0.0, 0.3)]}
    fill_rows(rows, target, _room(room), R)
    assert len(rows) == 2
    y = max(rows)
    assert 0.02 - 1e-9 <= y <= 0.03 + 1e-9
    assert rows[y] == [pytest.approx((0.0, 0.3), abs=1e-9)]
    assert target.difference(footprints(rows, R)).area < 1e-7


def test_a_short_fill_next_to_a_keep_out_counts_its_new_area_against_its_swath():
    # A 13 cm fill pass sanding a 2 cm strip: 9 % of its footprint's whole area (end discs
    # included) is new, 16 % of its 2 R swath. The rule takes the swath: the pass is added
    # and the strip covered. A 1 cm strip (8 % of the swath) gets no pass.
    length = 0.13
    room = _room(shapely.box(0, -0.05, length, 0.03))
    for strip, expect in ((0.02, True), (0.01, False)):
        target = shapely.box(0, 0, length, R + strip)
        rows = {0.0: [(0.0, length)]}
        new = strip * length
        swept = 2 * R * length + np.pi * R**2
        assert new / swept < FILL_MIN_GAIN_FRACTION <= new / (2 * R * length) or not expect
        fill_rows(rows, target, room, R)
        assert (len(rows) == 2) == expect, strip
        if expect:
            assert target.difference(footprints(rows, R)).area < 1e-7
