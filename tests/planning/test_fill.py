"""Contour passes: the pad's edge along the rim where the raster lines leave a strip."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon, box

import planning.passes
from planning import coverage, raster_path
from planning.fill import contour_passes, footprints
from planning.room import Room

R = 0.025  # the detail pad
L, W = 0.14, 0.13  # the test object's flat top


def _notched_top(notch_x: float, notch_y: float) -> tuple[np.ndarray, Polygon]:
    """The flat top with a corner notch (the crop takes a corner off next to a lower part)."""
    loop = np.array(
        [
            [-L / 2, -W / 2, 0.0],
            [L / 2, -W / 2, 0.0],
            [L / 2, W / 2 - notch_y, 0.0],
            [L / 2 - notch_x, W / 2 - notch_y, 0.0],
            [L / 2 - notch_x, W / 2, 0.0],
            [-L / 2, W / 2, 0.0],
        ]
    )
    return loop, Polygon(loop[:, :2])


def _plan_and_measure(loop: np.ndarray, poly: Polygon) -> tuple[float, float, np.ndarray]:
    g = np.mgrid[-L / 2 : L / 2 : 0.002, -W / 2 : W / 2 : 0.002].reshape(2, -1).T
    inside = shapely.contains_xy(poly, g[:, 0], g[:, 1])
    pts = np.column_stack([g[inside], np.zeros(inside.sum())])
    path = raster_path(pts, tool_radius=R, boundary=[loop])
    s = np.mgrid[-L / 2 - 0.01 : L / 2 + 0.01 : 0.001, -W / 2 - 0.01 : W / 2 + 0.01 : 0.001]
    s = s.reshape(2, -1).T
    target = shapely.contains_xy(poly, s[:, 0], s[:, 1])
    cov = coverage(
        path, np.column_stack([s, np.zeros(len(s))]), target, tool_radius=R, area_per_point_m2=1e-6
    )
    # the strip along the notched edge (passes run along x), away from the notch and corner
    x = s[:, 0]
    strip = target & (s[:, 1] > W / 2 - 0.004) & (x > -L / 2 + R) & (x < L / 2 - 0.04 - R)
    return cov.target_fraction, cov.off_target_area_m2, cov.covered_mask[strip]


def test_a_contour_pass_covers_the_strip_a_notch_leaves_along_the_edge(monkeypatch):
    # A 40 x 8 mm notch at a corner moves the last raster line in (Room.span: the strict room
    # is no longer whole along it), which leaves a ~9 mm strip along the edge: the contour
    # pass runs e = r - v from the outline, so its footprint reaches v beyond the edge.
    loop, poly = _notched_top(0.04, 0.008)
    with_contour, off, strip = _plan_and_measure(loop, poly)
    assert strip.all()
    assert with_contour >= 0.99
    # the footprint overruns the outline by at most v = 0.2 r all round
    assert off <= 2 * (L + W) * 0.2 * R + 1e-4
    # Without contour passes this strip was < 20 % covered before Room.end_slack (the boxcov
    # branch) stopped the notch from moving the last line in; now the raster and fill cover it
    # too, so the contour pass must at least not lose any of it (checked above) nor overrun.
    monkeypatch.setattr(planning.passes, "contour_passes", lambda *a, **k: [])
    without, _, _ = _plan_and_measure(loop, poly)
    assert with_contour >= without - 1e-3


def test_contour_passes_follow_the_room_boundary_only_next_to_uncovered_target():
    target = box(0.0, 0.0, 0.14, 0.13)
    e = R - 0.2 * R
    strict = target.buffer(-e, join_style="mitre")
    room = Room(strict=strict, soft=target.buffer(-0.5 * R, join_style="mitre"))
    # rows cover all but a 9 mm strip along the top edge
    ys = [0.0225, 0.0625, 0.0925 - 0.009]
    rows = {y: [(e, 0.14 - e)] for y in ys}
    chains = contour_passes(rows, target, room, R)
    assert len(chains) == 1
    chain = np.asarray(chains[0])
    # on the room's boundary (within the simplification), along the top edge y = 0.13 - e
    # and down the sides only as far as the corners' uncovered strip reaches
    ring = strict.exterior
    assert max(ring.distance(shapely.Point(p)) for p in chain) <= 0.04 * R + 1e-9
    top = np.abs(chain[:, 1] - (0.13 - e)) <= 0.04 * R
    assert np.ptp(chain[top, 0]) >= 0.14 - 2 * e - 0.04 * R - 1e-6
    assert chain[:, 1].min() >= 0.13 - 0.009 - 0.9 * R - e - 1e-6
    swept = footprints(rows, R).union(shapely.buffer(shapely.LineString(chain), R))
    assert target.difference(swept).area <= 0.02 * target.area
    # nothing uncovered: no contour pass
    full = {y: [(e, 0.14 - e)] for y in (0.0225, 0.0625, 0.1075)}
    assert contour_passes(full, target, room, R) == []


def test_beside_a_wall_the_pad_keeps_r_plus_margin_and_the_upright_stack_adds_nothing():
    # The slope's strip along the block wall: a flat region y in [0, W] with the top edge of a
    # 5 cm wall at y <= 0 as keep-out points (what the scan sees of the block). The detail
    # pad's stack (body radius = pad radius, then the wider F/T sensor and the last link)
    # stands upright here, so it never comes nearer the wall than the pad: the pad centre
    # keeps r + margin from the wall (plus ~3 mm: the keep-out grid grown by 1.5 cells, and
    # Room.span taking the edge line one 1 mm sample further in),
    # with or without the stack; the strip the pad leaves is that margin wide.
    g = np.mgrid[-L / 2 : L / 2 : 0.002, 0.0:W:0.002].reshape(2, -1).T
    pts = np.column_stack([g, np.zeros(len(g))])
    wx = np.arange(-L / 2 - 0.03, L / 2 + 0.03, 0.003)
    wy = np.arange(-0.02, 0.0 + 1e-9, 0.004)
    wall = np.array([(x, y, 0.05) for x in wx for y in wy])
    stack = ((0.025, 0.008, 0.088), (0.04, 0.088, 0.123), (0.05, 0.123, 0.249))
    loop = np.array([[-L / 2, 0, 0], [L / 2, 0, 0], [L / 2, W, 0], [-L / 2, W, 0]], float)
    margin = 0.006
    nearest = []
    for body in (None, stack):
        path = raster_path(
            pts,
            tool_radius=R,
            boundary=[loop],
            keep_out=wall,
            keep_out_margin_m=margin,
            tool_body=body,
        )
        nearest.append(float(path.positions[path.in_contact][:, 1].min()))
    assert nearest[1] == pytest.approx(nearest[0], abs=1e-6)
    assert R + margin <= nearest[0] <= R + margin + 0.0035
