"""Room.span: where the outer raster lines may go."""

from __future__ import annotations

import pytest
import shapely

from planning.room import Room

V = 0.0125  # edge overrun of the Ø125 mm pad at 20 % overlap


def test_span_of_a_short_row_room_allows_the_inset_difference_at_both_ends():
    # A 0.2 m long room (the chair's seat): the soft room (inset R - 1.5 v) is v / 2 longer
    # than the strict one (R - v) at each end, so the strict cross-section is 94 % of the soft
    # one on every row, below ROW_MIN_SHARE. With a 2 mm wiggle of the strict room at
    # y = -0.076 (a bump of the outline), the share held only there: the span shrank to
    # that millimetre and the two outer raster lines fell 0.7 mm apart. With the end slack the
    # span is the whole strict room, 1 mm samples in from its edges.
    strict = shapely.union(
        shapely.box(-0.1, -0.08, 0.1, 0.08), shapely.box(0.1, -0.077, 0.115, -0.075)
    )
    soft = shapely.box(-0.1 - V / 2, -0.08 - V / 2, 0.1 + V / 2, 0.08 + V / 2)
    lo, hi = Room(strict, soft, end_slack=V / 2).span(-0.09, 0.09, -1.0, 1.0)
    assert lo == pytest.approx(-0.079, abs=0.0011)
    assert hi == pytest.approx(0.079, abs=0.0011)
    lo0, hi0 = Room(strict, soft).span(-0.09, 0.09, -1.0, 1.0)
    assert hi0 - lo0 < 0.003  # without the slack: the wiggle's band only
