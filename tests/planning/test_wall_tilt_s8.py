"""The wall keep-out of a tilted pad (session 8): a pad leaning from the region's plane
reaches less far in it than its radius, towards the wall's side it leans from, and further,
by its thickness, towards the side it leans to."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from planning import PlanningError
from planning.walls import PadTilt, wall_keep_out

R, W, T = 0.025, 0.003, 0.008  # pad radius, wall clearance, pad thickness


def _wall() -> np.ndarray:
    """A straight wall edge along x = 0 (points at x <= 0, 1 mm apart), y in [-0.1, 0.1]."""
    g = np.mgrid[-0.01:0.0001:0.001, -0.1:0.1001:0.001].reshape(2, -1).T
    return g


def _front(geom: shapely.Geometry) -> float:
    """How far the keep-out reaches out of the wall (+x), in the middle of the wall."""
    band = shapely.box(-0.05, -0.02, 0.1, 0.02)
    return float(shapely.intersection(geom, band).bounds[2])


def _constant(axis: tuple[float, float, float], lag: float = 0.0) -> PadTilt:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    return PadTilt(
        R,
        T,
        lambda uv: np.tile(a, (len(uv), 1)),
        (lambda uv: np.full(len(uv), lag)) if lag else None,
    )


def test_an_untilted_pad_keeps_its_radius_plus_the_clearance() -> None:
    flat = wall_keep_out(_wall(), R + W)
    level = wall_keep_out(_wall(), R + W, tilt=_constant((0.0, 0.0, 1.0)))
    assert _front(flat) == pytest.approx(R + W, abs=2e-5)
    assert _front(level) == pytest.approx(R + W, abs=2e-5)
    assert level.symmetric_difference(flat).area < 1e-7


@pytest.mark.parametrize("deg", [5.0, 12.6, 30.0])
def test_a_pad_leaning_away_from_the_wall_reaches_r_cos_tilt(deg: float) -> None:
    d = math.radians(deg)
    geom = wall_keep_out(_wall(), R + W, tilt=_constant((math.sin(d), 0.0, math.cos(d))))
    # the leaning disc's shadow reaches r cos(tilt) towards -x; its thick rim leans away
    assert _front(geom) == pytest.approx(R * math.cos(d) + W, abs=3e-5)


@pytest.mark.parametrize("deg", [5.0, 12.6])
def test_a_pad_leaning_towards_the_wall_reaches_its_rim_and_thickness(deg: float) -> None:
    d = math.radians(deg)
    geom = wall_keep_out(_wall(), R + W, tilt=_constant((-math.sin(d), 0.0, math.cos(d))))
    assert _front(geom) == pytest.approx(R * math.cos(d) + T * math.sin(d) + W, abs=3e-5)


def test_the_axis_lag_is_taken_at_its_worst() -> None:
    d, lag = math.radians(12.0), math.radians(4.0)
    away = wall_keep_out(_wall(), R + W, tilt=_constant((math.sin(d), 0, math.cos(d)), lag))
    assert _front(away) == pytest.approx(R * math.cos(d - lag) + W, abs=3e-5)
    # leaning towards the wall by less than the lag: the rim may lean either way
    s = math.radians(2.0)
    toward = wall_keep_out(_wall(), R + W, tilt=_constant((-math.sin(s), 0, math.cos(s)), lag))
    assert _front(toward) == pytest.approx(R + T * math.sin(s + lag) + W, abs=3e-5)


def test_a_leaning_pad_is_kept_out_around_the_end_of_a_wall() -> None:
    # a single wall point: the keep-out is the pad's shadow grown by the clearance, so no
    # centre whose shadow comes within W of the point is outside it (sampled directions)
    d = math.radians(20.0)
    tilt = _constant((math.sin(d), 0.0, math.cos(d)))
    geom = wall_keep_out(np.zeros((1, 2)), R + W, tilt=tilt)
    for phi in np.linspace(0.0, 2.0 * math.pi, 73):
        e = np.array([math.cos(phi), math.sin(phi)])  # from the point to the pad centre
        # the pad's reach towards the point (direction -e): r sqrt(1 - (g . e)^2) + T (-g.e)+
        ge = -math.sin(d) * e[0]
        reach = R * math.sqrt(1.0 - ge**2) + T * max(ge, 0.0)
        inside = shapely.Point(*((reach + W - 2e-5) * e))
        outside = shapely.Point(*((reach + W + 2e-5) * e))
        assert geom.contains(inside), phi
        assert not geom.contains(outside), phi


def test_pad_tilt_refuses_bad_input() -> None:
    with pytest.raises(PlanningError, match="radius_m"):
        PadTilt(0.0, T, lambda uv: np.zeros((len(uv), 3)))
    with pytest.raises(PlanningError, match="thickness_m"):
        PadTilt(R, -0.001, lambda uv: np.zeros((len(uv), 3)))
    bad = PadTilt(R, T, lambda uv: np.zeros((len(uv), 2)))
    with pytest.raises(PlanningError, match=r"\(Q, 3\)"):
        wall_keep_out(_wall(), R + W, tilt=bad)
    with pytest.raises(PlanningError, match="exceeds the keep-out's radius"):
        wall_keep_out(_wall(), R - 0.001, tilt=_constant((0.0, 0.0, 1.0)))


class _Trough:
    """z = B x + C x²: the surface dips away from a wall at x < 0 and then rises, so the
    region's plane leans towards the wall (17 degrees) while the pad beside it stands upright
    (as on the freeform part beside the ramp, by 5 and 7 degrees)."""

    B, C = -0.3, 5.0

    def height(self, x: np.ndarray) -> np.ndarray:
        return self.B * x + self.C * x**2

    def project(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p = np.atleast_2d(np.asarray(p, dtype=float))
        x = p[:, 0]
        slope = self.B + 2.0 * self.C * x
        n = np.column_stack([-slope, np.zeros(len(p)), np.ones(len(p))])
        return np.column_stack([x, p[:, 1], self.height(x)]), n / np.linalg.norm(
            n, axis=1, keepdims=True
        )


STACK = ((0.025, T, 0.088), (0.04, 0.088, 0.123), (0.05, 0.123, 0.249))


def test_raster_path_brings_a_leaning_pad_nearer_the_wall_but_keeps_the_clearance() -> None:
    from planning import raster_path
    from planning.frame import fit_plane_frame

    model = _Trough()
    g = np.mgrid[0.0:0.12:0.002, 0.0:0.12:0.002].reshape(2, -1).T
    pts = model.project(np.column_stack([g, np.zeros(len(g))]))[0]
    # the wall: a block's top 3 cm above the trough's bottom, its edge at x = 0
    w = np.mgrid[-0.02:0.0001:0.002, -0.02:0.1401:0.002].reshape(2, -1).T
    wall = np.column_stack([w, np.full(len(w), 0.03)])
    loop = np.array([[0, 0, 0], [0.12, 0, 0], [0.12, 0.12, 0], [0, 0.12, 0]], float)
    loop = model.project(loop)[0]
    path = raster_path(
        pts,
        tool_radius=R,
        overlap=0.2,
        boundary=[loop],
        model=model,
        walls=wall,
        wall_clearance_m=W,
        tool_body=STACK,
    )
    frame = fit_plane_frame(pts)
    on = path.in_contact
    c = frame.to_plane(path.positions[on])
    a = np.stack([path.normals[on] @ ax for ax in (frame.u, frame.v, frame.normal)], axis=1)
    q = frame.to_plane(wall)[:, :2]
    # in the plane, the pad centres by the wall come nearer than r + W to its points ...
    near = np.array([np.linalg.norm(q - ci[:2], axis=1).min() for ci in c])
    assert near.min() < R + W - 0.0003
    # ... but the pad itself, a disc on the executed axis with its thickness, seen in the
    # plane (the wall's face stands along the plane's normal below its top), keeps W from
    # every wall point (independent of the planner: its shadow sampled on its rims)
    phi = np.linspace(0.0, 2.0 * np.pi, 181, endpoint=False)
    wall_pts = shapely.MultiPoint(q)
    worst = np.inf
    for ci, ai in zip(c[near < R + W + 0.002], a[near < R + W + 0.002], strict=True):
        ai = ai / np.linalg.norm(ai)
        e1 = np.cross(ai, [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(ai, e1)
        rim = ci + R * (np.outer(np.cos(phi), e1) + np.outer(np.sin(phi), e2))
        shadow = shapely.convex_hull(shapely.MultiPoint(np.vstack([rim, rim + T * ai])[:, :2]))
        worst = min(worst, float(shapely.distance(wall_pts, shadow)))
    assert worst >= W - 0.0002
