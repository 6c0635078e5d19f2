"""The strip a wall leaves: the pad keeps the wall clearance, not the clearance plus grid slack.

Session 6 measured the slope's strip by the block (3-4 % of the target over 11 seeds): the pad
centre kept 3-6 mm from the block for a 2 mm clearance. Two causes, each with a closed form
here: the wall's keep-out (a grid dilation grown by 1.5 cells, ~1.3 mm) and the tool stack's
keep-out (whole grid cells blocked with half a cell's diagonal of slack, 1.1-2.7 mm).
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from planning import PlanningError, raster_path
from planning.clearance import body_keep_out, stack_distance
from planning.walls import level_set, wall_keep_out

R = 0.025  # the detail pad
C = 0.002  # the wall clearance
L, W = 0.14, 0.13
STACK = ((0.025, 0.008, 0.088), (0.04, 0.088, 0.123), (0.05, 0.123, 0.249))


def _flat_lift(uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    uv = np.atleast_2d(uv)
    return np.c_[uv, np.zeros(len(uv))], np.tile([0.0, 0.0, 1.0], (len(uv), 1))


def _wall(height: float = 0.03) -> np.ndarray:
    """A wall rising beside the plane z = 0 with its face at y = 0: face points 3 mm apart
    from 1 cm up to `height`, and its top back to y = -2 cm."""
    x = np.arange(-L / 2 - 0.03, L / 2 + 0.03, 0.003)
    face = np.array([(a, 0.0, z) for a in x for z in np.arange(0.01, height + 1e-9, 0.003)])
    top = np.array([(a, b, height) for a in x for b in np.arange(-0.02, 0.0, 0.003)])
    return np.vstack([face, top])


def _region() -> tuple[np.ndarray, np.ndarray]:
    g = np.mgrid[-L / 2 : L / 2 : 0.002, 0.0:W:0.002].reshape(2, -1).T
    pts = np.column_stack([g, np.zeros(len(g))])
    loop = np.array([[-L / 2, 0, 0], [L / 2, 0, 0], [L / 2, W, 0], [-L / 2, W, 0]], float)
    return pts, loop


def test_level_set_of_a_cone_is_its_disc() -> None:
    h = 0.001
    g = np.mgrid[0:101, 0:101].reshape(2, -1).T * h
    field = np.linalg.norm(g - 0.05, axis=1).reshape(101, 101)
    disc = level_set(field, (0.0, 0.0), h, 0.03)
    # inscribed polygon through points on the circle: area within the sagitta's share
    assert disc.area == pytest.approx(np.pi * 0.03**2, rel=2e-3)
    assert disc.area <= np.pi * 0.03**2
    assert level_set(field, (0.0, 0.0), h, -1.0).is_empty


def test_wall_keep_out_front_is_the_radius_from_the_edge() -> None:
    # points on and behind the line y = 0: everything within rho of them ends at y = rho
    wall = _wall()[:, :2]
    rho = R + C
    ko = wall_keep_out(wall, rho, within=(-L / 2, 0.0, L / 2, W))
    for x in (-0.05, 0.0, 0.031, 0.05):
        front = shapely.LineString([(x, -0.01), (x, W)]).intersection(ko).bounds[3]
        near = wall[np.abs(wall[:, 0] - x) < rho]
        exact = float(np.max(near[:, 1] + np.sqrt(rho**2 - (near[:, 0] - x) ** 2)))
        assert exact <= front <= exact + 2e-5
    # it covers the exact union of discs (shapely's, finely segmented) within the bounds
    exact = shapely.buffer(shapely.multipoints(wall[wall[:, 1] > -0.003]), rho, quad_segs=64)
    inside = exact.intersection(shapely.box(-L / 2, 0.0, L / 2, W))
    assert inside.difference(ko).area < 1e-9


def test_wall_keep_out_refuses_bad_input() -> None:
    with pytest.raises(PlanningError, match=r"\(P, 2\)"):
        wall_keep_out(np.zeros((4, 3)), 0.01)
    with pytest.raises(PlanningError, match="radius_m"):
        wall_keep_out(np.zeros((4, 2)), 0.0)
    assert wall_keep_out(np.zeros((0, 2)), 0.01).is_empty


def test_stack_distance_closed_form() -> None:
    # one cylinder of radius 2 cm from 1 cm to 5 cm above the pad face at the origin
    cyl = [(0.02, 0.01, 0.05)]
    pts = np.array(
        [
            [0.03, 0.0, 0.03],  # beside: 1 cm out
            [0.0, 0.0, 0.07],  # above: 2 cm over its top
            [0.023, 0.0, 0.054],  # past the rim: hypot(3 mm, 4 mm)
            [0.015, 0.0, 0.03],  # inside: 5 mm from the side
        ]
    )
    got = [float(stack_distance(np.zeros((1, 2)), _flat_lift, p[None], cyl, 1.0)[0]) for p in pts]
    np.testing.assert_allclose(got, [0.01, 0.02, 0.005, -0.005], atol=1e-12)
    # capped: far points give the cap
    assert stack_distance(np.zeros((1, 2)), _flat_lift, pts[:1], cyl, 0.004)[0] == 0.004


def test_body_keep_out_ends_at_the_stack_radius_plus_the_margin() -> None:
    # a stack wider than the pad (3 cm from 8 mm up) beside a 3 cm wall at y = 0 on a flat
    # plane: the stack blocks pad centres closer than 3 cm + the margin to the face
    wall = _wall()
    stack = [(0.03, 0.008, 0.088)]
    blocked = body_keep_out(
        (-L / 2, 0.0, L / 2, W), lambda p: p, _flat_lift, wall, stack, C, R / 16
    )
    for x in (-0.04, 0.0, 0.02):
        front = shapely.LineString([(x, 0.0), (x, W)]).intersection(blocked).bounds[3]
        assert 0.03 + C <= front <= 0.03 + C + 2e-4


def test_beside_a_wall_the_pad_keeps_the_clearance_not_more() -> None:
    # The strip between the wall's face and the pad is the clearance: the nearest pass centre
    # lies R + C from the face (the robust edge of a clean edge lies 0.4 mm behind it, its
    # 95th percentile), plus Room.span's sampling (1 mm apart, then one sample in): up to
    # 1 mm where the front falls on a sample (the pad alone here), 2 mm where it falls just
    # past one (the stack's contour lies 0.1 mm out). Before session 6: 3.0 mm beyond R + C
    # with the pad alone and with the stack (whose body is as wide as the pad).
    pts, loop = _region()
    wall = _wall()
    for body, slack in ((None, 0.0011), (STACK, 0.0021)):
        path = raster_path(
            pts, tool_radius=R, boundary=[loop], walls=wall, wall_clearance_m=C, tool_body=body
        )
        near = float(path.positions[path.in_contact][:, 1].min())
        assert R + C - 0.0006 <= near <= R + C + slack, body
