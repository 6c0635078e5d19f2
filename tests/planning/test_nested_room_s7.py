"""Raster lines where the strict room pokes out of the soft room (session 7, issue 7).

With the rim inset measured on the surface (`planning.room.surface_inset`) both rooms are
unions of grid cells simplified by a cell, so the strict room (inset e) can reach up to a
cell beyond the soft room (the smaller inset). `Room.segments` keeps a soft piece only with
the strict pieces inside it, so a line along which the strict room poked out had no segment
and was dropped: the test object's freeform part, sampled seed 16, kept 2 of its 4 lines
(gap 82.9 mm for the nominal 40) and fill and contour passes covered the rest (path 0.77 m,
the other seeds 0.47-0.72)."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import box

from planning.passes import plan_rows
from planning.region import Region2D

R = 0.025
OVERLAP = 0.2
V = R * OVERLAP
E = R - V  # the strict inset
SOFT = R - 1.5 * V  # the soft inset
HALF_L, HALF_W = 0.1, 0.07
POKE = 0.0025  # how far the strict room reaches beyond the soft one (under the 3.1 mm cell)


def _surface_room(inset: float):
    room = box(-HALF_L, -HALF_W, HALF_L, HALF_W).buffer(-inset, join_style="mitre")
    if inset >= E - 1e-12:  # the strict room: a run of cells beyond the soft room's end
        room = room.union(box(0.0, -0.03, HALF_L - SOFT + POKE, 0.03))
    return room


@pytest.mark.parametrize("poke", [True, False])
def test_every_line_is_kept_where_the_strict_room_pokes_out_of_the_soft(poke: bool) -> None:
    outline = box(-HALF_L, -HALF_W, HALF_L, HALF_W)
    inset_room = _surface_room if poke else (lambda i: outline.buffer(-i, join_style="mitre"))
    plan = plan_rows(
        Region2D(outer=outline, holes=()),
        np.array([1.0, 0.0]),
        np.array([0.0, 1.0]),
        R,
        2 * R * (1 - OVERLAP),
        None,
        V,
        inset_room,
    )
    ys = sorted(plan.regular)
    # the lines span the strict room's extent across (the rim inset on the surface: no edge
    # inset beyond it; `Room.span` samples it 1 mm apart and takes one sample further in),
    # the fewest at equal gaps <= the spacing: 4 over 2 x (0.07 - 0.02)
    assert ys == pytest.approx(np.linspace(-(HALF_W - E), HALF_W - E, 4), abs=2.5e-3)
    assert np.diff(ys) == pytest.approx(np.full(3, (ys[-1] - ys[0]) / 3), abs=1e-9)
    assert plan.ideal_passes == 4 and set(plan.rows) == set(plan.regular)
    # the ends come out e - sqrt(R² - (gap/2)²) beyond the strict room (`end_reach`) ...
    gap = ys[1] - ys[0]
    ext = E - np.sqrt(R**2 - (gap / 2) ** 2)
    for y in ys:
        ((x0, x1),) = plan.rows[y]
        assert x0 == pytest.approx(-(HALF_L - E) - ext, abs=1e-6)
        # ... and where the strict room pokes out of the soft room, no further than the soft
        # room's end (a pass end never leaves it)
        end = HALF_L - SOFT if poke and abs(y) < 0.03 else HALF_L - E + ext
        assert x1 == pytest.approx(end, abs=1e-6)
