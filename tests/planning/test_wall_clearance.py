"""Walls beside the region: a small clearance from their robust edge, not the excluded margin."""

from __future__ import annotations

import numpy as np
import pytest

from planning import PlanningError, raster_path, robust_edge

R = 0.025  # the detail pad
L, W = 0.14, 0.13  # the test object's slope, about
STACK = ((0.025, 0.008, 0.088), (0.04, 0.088, 0.123), (0.05, 0.123, 0.249))


def _wall_top(seed: int, sigma: float = 0.001) -> np.ndarray:
    """The top of a 5 cm wall ending at y = 0 (what the scan sees of the block beside the
    slope: its top, not its face), points 2 mm apart with noise along y that frays the edge."""
    rng = np.random.default_rng(seed)
    g = np.mgrid[-L / 2 - 0.03 : L / 2 + 0.03 : 0.002, -0.03:0.001:0.002].reshape(2, -1).T
    g[:, 1] += rng.normal(0.0, sigma, len(g))
    return np.column_stack([g, np.full(len(g), 0.05)])


def _region() -> tuple[np.ndarray, np.ndarray]:
    g = np.mgrid[-L / 2 : L / 2 : 0.002, 0.0:W:0.002].reshape(2, -1).T
    pts = np.column_stack([g, np.zeros(len(g))])
    loop = np.array([[-L / 2, 0, 0], [L / 2, 0, 0], [L / 2, W, 0], [-L / 2, W, 0]], float)
    return pts, loop


def test_the_robust_edge_ignores_the_fray_of_a_noisy_edge() -> None:
    wall = _wall_top(0)
    raw = wall[:, 1].max()
    edge = robust_edge(wall[:, :2])
    assert raw > 0.0025  # 1 mm noise frays the edge by ~3 sigma towards the region
    # the true edge is y = 0; the robust one lies within 2 sigma of it, a millimetre or more
    # nearer than the fray
    assert -0.0015 <= edge[:, 1].max() <= 0.002
    assert edge[:, 1].max() <= raw - 0.001
    # points deep in the wall keep their place; none moves out of the wall
    deep = (wall[:, 1] < -0.012) & (wall[:, 1] > -0.018)  # (the far edge at -3 cm frays too)
    np.testing.assert_array_equal(edge[deep], wall[deep, :2])
    assert np.all(np.linalg.norm(edge - wall[:, :2], axis=1) < 0.006)


def test_robust_edge_refuses_bad_input() -> None:
    with pytest.raises(PlanningError, match=r"\(P, 2\)"):
        robust_edge(np.zeros((5, 3)))
    with pytest.raises(PlanningError, match="quantile"):
        robust_edge(np.zeros((5, 2)), quantile=0.2)
    with pytest.raises(PlanningError, match="radius_m"):
        robust_edge(np.zeros((5, 2)), radius_m=0.0)


@pytest.mark.parametrize("body", [None, STACK], ids=["pad", "pad+stack"])
def test_beside_a_wall_the_pad_keeps_the_wall_clearance_from_the_robust_edge(body) -> None:
    # The same wall as an excluded region keeps the pad r + 6 mm from its nearest noisy point
    # (>= r + 8 mm from the true edge); as a wall, r + 2 mm from its robust edge (within
    # 2 sigma of the true one), plus the keep-out grid (~1 mm) and Room.span's 1 mm step.
    pts, loop = _region()
    wall = _wall_top(1)
    common = dict(tool_radius=R, boundary=[loop], tool_body=body)
    excluded = raster_path(pts, keep_out=wall, keep_out_margin_m=0.006, **common)
    walled = raster_path(pts, walls=wall, wall_clearance_m=0.002, **common)
    near_ex = float(excluded.positions[excluded.in_contact][:, 1].min())
    near_wall = float(walled.positions[walled.in_contact][:, 1].min())
    assert near_ex >= R + 0.006 + 0.002
    assert R + 0.002 - 0.0015 <= near_wall <= R + 0.002 + 0.002 + 0.002
    assert near_wall < near_ex - 0.004


def test_wall_clearance_is_checked() -> None:
    pts, loop = _region()
    with pytest.raises(PlanningError, match="wall_clearance_m"):
        raster_path(pts, tool_radius=R, boundary=[loop], walls=_wall_top(0), wall_clearance_m=-1)


def _scalloped_wall_side() -> tuple[dict, object, object, float]:
    """Raster lines across a wall (x = 0) ending where the room for the tool centre begins,
    r + 2.4 mm from it (the wall clearance, its edge estimate and the keep-out grid): each
    pass end's disc leaves a scallop at the wall between the lines, 40 mm apart (the nominal spacing)."""
    from shapely.geometry import box

    from planning.room import Room

    e, wall_room = 0.8 * R, R + 0.0024
    target = box(0.0, 0.0, 0.14, 0.165)
    strict = box(wall_room, e, 0.14 - e, 0.165 - e)
    room = Room(strict=strict, soft=box(wall_room, 0.5 * R, 0.14 - 0.5 * R, 0.165 - 0.5 * R))
    rows = {float(y): [(wall_room, 0.14 - e)] for y in np.linspace(0.0225, 0.1425, 4)}
    return rows, target, room, wall_room


def test_a_contour_pass_takes_the_scallops_between_pass_ends_at_a_wall() -> None:
    # Judged whole, the room's boundary near the uncovered pieces ran round the corners and
    # along edges with only scraps uncovered, and it lay beyond 0.9 r of the wall's strip:
    # no contour pass, the scallops (~2 % of the freeform region) stayed. Judged per window,
    # the pass runs along the wall side, where it sands the scallops.
    import shapely

    from planning.fill import (
        CONTOUR_SIMPLIFY_RADII,
        contour_passes,
        footprints,
        trace_footprints,
    )

    rows, target, room, wall_room = _scalloped_wall_side()
    chains = contour_passes(rows, target, room, R)
    # a chain runs along the wall side of the room (its corners may turn onto the ends)
    on_side = [np.asarray(c)[np.abs(np.asarray(c)[:, 0] - wall_room) < 1e-3] for c in chains]
    assert max((np.ptp(p[:, 1]) for p in on_side if len(p)), default=0.0) >= 0.09
    near_wall = shapely.geometry.box(0.0, 0.0, 0.01, 0.165)
    before = near_wall.intersection(target.difference(footprints(rows, R))).area
    swept = footprints(rows, R).union(trace_footprints(chains, R))
    after = near_wall.intersection(target.difference(swept)).area
    # the strip no pad centre on the (simplified, 0.02 r inset) room boundary reaches
    unreachable = (wall_room + CONTOUR_SIMPLIFY_RADII * R - R) * 0.165
    assert before > 1.8 * unreachable
    # at least 2/3 of what the lines left beyond that strip is sanded
    assert after - unreachable <= (before - unreachable) / 3.0
