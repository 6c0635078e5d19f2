"""The tool stack clears a neighbour for every axis within the executed axis's tolerance.

On the dome the executed tool axis lags the planned normal by up to ~4 deg (planning.clearance),
so a stack planned exactly on the normal with the walls' 2 mm touched the neighbouring block.
"""

from __future__ import annotations

import numpy as np
import pytest
from sphere_model import DETAIL_STACK, SphereModel, stack_clearance

from planning import PlanningError
from planning.clearance import STACK_AXIS_LAG_M, STACK_MAX_TILT_RAD, body_blocked, lag_tilt
from planning.raster import raster_path
from planning.walls import WALL_CLEARANCE_M

STACK = DETAIL_STACK


def _ball(radius: float):
    """Plane points lifted onto the top of a sphere about the origin (turn 1 / radius per m)."""

    def lift(uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        z = np.sqrt(radius**2 - (uv**2).sum(axis=1))
        p = np.column_stack([uv, z])
        return p, p / radius

    return lift


def _flat(uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.column_stack([uv, np.zeros(len(uv))]), np.tile([0.0, 0.0, 1.0], (len(uv), 1))


@pytest.mark.parametrize("radius", [0.1, 0.2])
def test_on_a_sphere_the_lag_tilts_the_axis_by_lag_over_radius(radius: float) -> None:
    tilt = lag_tilt(_ball(radius), (-0.02, -0.02, 0.02, 0.02), axis_lag_m=0.0042)
    t = 0.0042 / radius  # the normal turns 1 / R per metre; below the 4 deg cap for R >= 6.1 cm
    assert t < STACK_MAX_TILT_RAD
    got = tilt(np.array([[0.0, 0.0], [0.013, -0.007], [-0.019, 0.019]]))
    np.testing.assert_allclose(got, t, rtol=0.03)


def test_the_lag_tilt_is_capped_and_zero_on_a_plane() -> None:
    box = (-0.02, -0.02, 0.02, 0.02)
    uv = np.array([[0.0, 0.0], [0.01, 0.01]])
    # R 3 cm: lag / R = 8 deg, capped at 4
    np.testing.assert_allclose(lag_tilt(_ball(0.03), box)(uv), STACK_MAX_TILT_RAD)
    np.testing.assert_array_equal(lag_tilt(_flat, box)(uv), 0.0)


def test_the_tilt_widens_the_cylinder_by_h_sin_t() -> None:
    uv = np.zeros((1, 2))
    t, h = np.radians(3.0), 0.06
    edge = 0.025 + 0.002 + h * np.sin(t)
    inside = np.array([[edge - 2e-4, 0.0, h]])
    outside = np.array([[edge + 2e-4, 0.0, h]])
    assert not body_blocked(uv, _flat, inside, STACK, 0.002)[0]  # on the normal it clears
    assert body_blocked(uv, _flat, inside, STACK, 0.002, t)[0]
    assert not body_blocked(uv, _flat, outside, STACK, 0.002, t)[0]
    # per pad centre
    two = np.zeros((2, 2))
    np.testing.assert_array_equal(
        body_blocked(two, _flat, inside, STACK, 0.002, np.array([0.0, t])), [False, True]
    )
    # the tilted axis reaches (radius + margin) sin t below the body's start
    low = np.array([[0.02, 0.0, 0.008 - 0.5 * 0.027 * np.sin(t)]])
    assert not body_blocked(uv, _flat, low, STACK, 0.002)[0]
    assert body_blocked(uv, _flat, low, STACK, 0.002, t)[0]


def test_bad_tilt_or_lag_is_refused() -> None:
    uv, ko = np.zeros((1, 2)), np.ones((1, 3))
    with pytest.raises(
        PlanningError, match=r"tilt_rad must be in \[0, pi/4\) rad; got -0.1 at row 0"
    ):
        body_blocked(uv, _flat, ko, STACK, 0.002, -0.1)
    box = (0.0, 0.0, 0.01, 0.01)
    with pytest.raises(PlanningError, match=r"axis_lag_m must be a finite length >= 0 m"):
        lag_tilt(_flat, box, axis_lag_m=float("nan"))
    with pytest.raises(PlanningError, match=r"max_tilt_rad must be in \[0, pi/4\)"):
        lag_tilt(_flat, box, max_tilt_rad=1.0)


def test_the_dome_stack_clears_the_block_wall_for_every_tilt_within_the_tolerance() -> None:
    """The test object's dome (R 6 cm, 4 cm high) 1.3 cm from a wall 2 cm taller: every
    contact pose's stack, on any axis within the lag's tilt (4 deg) of the normal, keeps the walls'
    clearance from the wall (checked here on the sphere's closed-form normal, independently
    of planning.clearance)."""
    R, c = 0.06, np.array([0.07, 0.0, -0.02])
    rng = np.random.default_rng(0)
    d = rng.normal(size=(30000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    cap = c + R * d[d[:, 2] > 1 / 3]
    wall = np.mgrid[-0.03:0.0:0.002, -0.06:0.06:0.002, 0.0:0.06:0.002].reshape(3, -1).T
    wall = wall[(wall[:, 0] > -0.002) | (wall[:, 2] > 0.058)]  # its face and top
    path = raster_path(cap, tool_radius=0.025, model=SphereModel(c, R), walls=wall, tool_body=STACK)
    p = path.positions[path.in_contact]
    assert len(p) > 20
    worst = stack_clearance(p, c, min(STACK_MAX_TILT_RAD, STACK_AXIS_LAG_M / R), wall)
    assert worst >= WALL_CLEARANCE_M
