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
