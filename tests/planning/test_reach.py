"""planning.reach: the reachable share of a region and its loss by cause, against closed forms."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import planning
from planning.reach import SAMPLES_PER_RADIUS

R = 0.025  # the detail pad
L = 0.2  # side of the square region
#: the sampling error of a share: a tenth of a reach grid cell along the region's perimeter
TOL = 4 * L * 0.1 * (R / SAMPLES_PER_RADIUS) / L**2


def _square(size: float = L) -> tuple[np.ndarray, list[np.ndarray]]:
    g = np.mgrid[0:size:0.004, 0:size:0.004].reshape(2, -1).T
    pts = np.c_[g, np.zeros(len(g))]
    loop = np.array([[0, 0, 0], [size, 0, 0], [size, size, 0], [0, size, 0]], dtype=float)
    return pts, [loop]


def _disc_loop(cx: float, cy: float, radius: float, n: int = 256) -> np.ndarray:
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.c_[cx + radius * np.cos(t), cy + radius * np.sin(t), np.zeros(n)]


def test_square_without_overrun_loses_its_four_corners_to_the_rim_rule() -> None:
    # v = 0: the centre keeps r from the outline, so the footprints miss the four corner
    # pieces outside the quarter discs: 4 (1 - pi / 4) r² of the L² square.
    pts, boundary = _square()
    path = planning.raster_path(pts, tool_radius=R, boundary=boundary, edge_overrun_m=0.0)
    reach = planning.pad_reach(path.room)
    corners = 4 * (1 - math.pi / 4) * R**2 / L**2
    assert reach.share("rim") == pytest.approx(corners, abs=TOL)
    assert reach.reachable_fraction == pytest.approx(1 - corners, abs=TOL)
    assert [c for c, _ in reach.lost] == ["rim"]
    assert reach.target_area_m2 == pytest.approx(L**2, rel=0.01)


def test_wall_along_one_side_leaves_a_strip_of_the_wall_clearance() -> None:
    # A wall rising along x = L: the pad keeps WALL_CLEARANCE_M from its robust edge (which
    # lies up to ~0.5 mm behind the first row of wall points), so a strip that wide along the
    # whole side is out of reach, charged to the wall; the corners stay the rim's.
    pts, boundary = _square()
    xs, ys, zs = np.arange(L, L + 0.02, 0.001), np.arange(-0.01, L + 0.01, 0.001), [0.01, 0.02]
    wall = np.array([[x, y, z] for x in xs for y in ys for z in zs])
    path = planning.raster_path(
        pts, tool_radius=R, boundary=boundary, edge_overrun_m=0.0, walls=wall
    )
    # 1 mm samples: the 3 mm strip is resolved to 0.5 mm across
    reach = planning.pad_reach(path.room, samples_per_radius=25)
    c = planning.WALL_CLEARANCE_M
    assert (c - 0.0005) / L <= reach.share("wall") <= (c + 0.0006 + 0.0005) / L
    corners = 4 * (1 - math.pi / 4) * R**2 / L**2
    assert reach.share("rim") == pytest.approx(corners, abs=TOL)
    assert reach.reachable_fraction == pytest.approx(
        1 - reach.share("rim") - reach.share("wall"), abs=1e-12
    )


def test_disc_with_the_default_overrun_is_reached_whole() -> None:
    # The soft room keeps r - 1.5 v from the rim; the footprint reaches v / 2 beyond it.
    loop = _disc_loop(0.0, 0.0, 0.06)
    g = np.mgrid[-0.06:0.06:0.004, -0.06:0.06:0.004].reshape(2, -1).T
    pts = np.c_[g[np.hypot(*g.T) <= 0.06], np.zeros(int((np.hypot(*g.T) <= 0.06).sum()))]
    path = planning.raster_path(pts, tool_radius=R, boundary=[loop])
    reach = planning.pad_reach(path.room)
    assert reach.reachable_fraction == pytest.approx(1.0, abs=0.002)
    assert reach.target_area_m2 == pytest.approx(math.pi * 0.06**2, rel=0.01)


def test_a_disc_too_narrow_for_the_pad_is_charged_whole_to_narrow() -> None:
    # Two discs: 6 cm and 1.2 cm radius; the small one is narrower than the 2 (r - v) = 4 cm
    # the tool centre needs, so it is dropped and all of it is out of reach.
    big, small = 0.06, 0.012
    loops = [_disc_loop(0.0, 0.0, big), _disc_loop(0.1, 0.0, small)]
    g = np.mgrid[-0.06:0.12:0.003, -0.06:0.06:0.003].reshape(2, -1).T
    keep = (np.hypot(*g.T) <= big) | (np.hypot(g[:, 0] - 0.1, g[:, 1]) <= small)
    pts = np.c_[g[keep], np.zeros(int(keep.sum()))]
    path = planning.raster_path(pts, tool_radius=R, boundary=loops)
    assert len(path.dropped_pieces) == 1
    reach = planning.pad_reach(path.room)
    share = small**2 / (big**2 + small**2)
    assert reach.share("narrow") == pytest.approx(share, rel=0.05)
    assert reach.reachable_fraction == pytest.approx(1 - share, abs=0.003)


def test_room_survives_the_feed_step_and_the_covered_share_is_at_most_the_reach() -> None:
    pts, boundary = _square()
    path = planning.raster_path(pts, tool_radius=R, boundary=boundary)
    slowed = replace(path, feed_note="x")
    assert slowed.room is path.room
    reach = planning.pad_reach(path.room)
    planned = reach.path_share(path)
    assert 0.9 < planned <= reach.reachable_fraction + 1e-12


def test_bad_input_is_refused_with_what_was_wrong() -> None:
    with pytest.raises(planning.PlanningError, match="needs a PadRoom"):
        planning.pad_reach("room")  # type: ignore[arg-type]
    pts, boundary = _square()
    room = planning.raster_path(pts, tool_radius=R, boundary=boundary).room
    assert room is not None
    with pytest.raises(planning.PlanningError, match="one surface room and planned flag"):
        planning.pad_reach(replace(room, planned=()))
    with pytest.raises(planning.PlanningError, match="tool_radius_m must be"):
        planning.pad_reach(replace(room, tool_radius_m=float("nan")))
    with pytest.raises(planning.PlanningError, match=r"samples_per_radius must be in \[2, 100\]"):
        planning.pad_reach(room, samples_per_radius=0.5)
    with pytest.raises(planning.PlanningError, match="unknown cause 'sun'"):
        planning.pad_reach(room).share("sun")
