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
