"""A regular line cut by a small bite of a keep-out area (session 7, issue 7 section 3).

On the chair's seat the last raster line met a corner of the tool stack's keep-out beside the
seat's rising rim on 2 of 20 seeds (a 3-24 mm cut); the tool lifted off between the two
pieces (up and down the 5 cm approach height) and the path came out 0.10 m (12 %) longer
than on the other seeds. The move between the pieces now follows the room's boundary round
the cut in contact (`planning.passes.gap_links`): the path is as long as with no cut plus
the detour."""

from __future__ import annotations

import numpy as np
import pytest

from planning import MOVE_KINDS, raster_path
from planning.passes import GAP_LINK_MAX_DETOUR_M

R = 0.0625
OVERLAP = 0.2
V = R * OVERLAP
EDGE = R - V / 2  # the edge lines' inset across the passes
MARGIN = 0.006  # raster_path's default keep_out_margin_m
LENGTH = 0.6
LIFT = MOVE_KINDS.index("lift")
TRANSITION = MOVE_KINDS.index("transition")


def _plan(geom, n_lines: int, bite: float):
    """Lines 0.1 m apart across a rectangle; one keep-out point beyond the top rim whose
    footprint clearance r + margin reaches `bite` below the top line (negative: short of it)."""
    width = 2 * EDGE + 0.1 * (n_lines - 1)
    top_line = width / 2 - EDGE
    ko = np.array([[0.01, top_line + R + MARGIN - bite, 0.0]])
    assert ko[0, 1] > width / 2  # beyond the rim, like the seat's rising rim beyond the area
    pts, _ = geom.grid_samples((-LENGTH / 2, -width / 2), (LENGTH / 2, width / 2), 0.005)
    path = raster_path(
        pts, boundary=[geom.rectangle_loop(LENGTH, width)], overlap=OVERLAP, keep_out=ko
    )
    return path, ko, top_line


@pytest.mark.parametrize("n_lines", [2, 3])  # the top line run backward, forward
def test_a_line_cut_by_a_small_bite_goes_round_it_in_contact(geom, n_lines: int) -> None:
    path, ko, top_line = _plan(geom, n_lines, bite=0.004)
    whole, _, _ = _plan(geom, n_lines, bite=-0.01)
    assert whole.metrics.n_lifts == 0 and whole.metrics.n_passes == n_lines
    m = path.metrics
    assert (m.n_passes, m.n_fill_passes, m.repeated_lines) == (n_lines, 0, 0)
    # the top line is cut (its pass poses leave out the bite) ...
    on_top = (path.move == MOVE_KINDS.index("pass")) & np.isclose(path.positions[:, 1], top_line)
    x = np.sort(path.positions[on_top, 0])
    assert np.diff(x).max() > 0.03
    # ... and the tool stays on the surface between its pieces: no lift (there was one)
    assert m.n_lifts == 0 and not (path.move == LIFT).any()
    # every pose in contact keeps the footprint r + margin from the keep-out point
    contact = path.positions[path.in_contact]
    assert np.hypot(*(contact[:, :2] - ko[0, :2]).T).min() >= R + MARGIN - 1e-9
    # the way round stays below the cut line (it ends on it)
    round_cut = (path.move == TRANSITION) & (np.abs(path.positions[:, 0] - 0.01) < 0.05)
    assert round_cut.any() and (path.positions[round_cut, 1] <= top_line + 1e-9).all()
    # the same region gives the same path: as long as with no cut plus the detour (the lift
    # made it 0.1 m longer)
    extra = path.length_m - whole.length_m
    assert 0.0 < extra < GAP_LINK_MAX_DETOUR_M
    assert extra < 0.02  # a 4 mm bite of a 74 mm disc: the way round is ~1 cm longer
