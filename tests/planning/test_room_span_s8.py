"""Room.span puts the outer raster lines within half a millimetre of where the strict room
starts to span its row (session 8: sampled 1 mm apart, then one sample further in, they sat
1-2 mm inside, which on the freeform part left the corners by the ramp's wall unsanded)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from planning.room import Room


@pytest.mark.parametrize("offset", np.linspace(0.0, 0.001, 5))
def test_the_outer_lines_lie_at_most_half_a_millimetre_inside_the_strict_room(
    offset: float,
) -> None:
    # a rectangle room, its long sides at y = y0 and y1 (wherever the grid of samples falls)
    y0, y1 = -0.0437 + offset, 0.0413 - offset
    strict = shapely.box(-0.05, y0, 0.05, y1)
    soft = shapely.box(-0.0525, y0 - 0.0025, 0.0525, y1 + 0.0025)
    lo, hi = Room(strict, soft, end_slack=0.0025).span(-0.07, 0.07, -1.0, 1.0)
    assert y0 <= lo <= y0 + 0.0005
    assert y1 - 0.0005 <= hi <= y1
