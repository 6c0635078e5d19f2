"""The tool stack clears a neighbour for every axis within the executed axis's tolerance.

On the dome the executed tool axis lags the planned normal by up to ~4 deg (planning.clearance),
so a stack planned exactly on the normal with the walls' 2 mm touched the neighbouring block.
"""

from __future__ import annotations

import numpy as np
import pytest

from planning import PlanningError
from planning.clearance import STACK_AXIS_LAG_M, STACK_MAX_TILT_RAD, body_blocked
from planning.raster import raster_path
from planning.walls import WALL_CLEARANCE_M

STACK = ((0.025, 0.008, 0.088), (0.04, 0.088, 0.123))  # the detail pad's body and F/T sensor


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
def test_on_a_sphere_the_cylinder_widens_by_h_sin_of_lag_over_radius(radius: float) -> None:
    lag = 0.0042
    t = lag / radius  # below the 4 deg cap for R >= 6.1 cm
    assert t < STACK_MAX_TILT_RAD
    lift = _ball(radius)
    uv = np.zeros((1, 2))
    h = 0.06
    edge = 0.025 + 0.002 + h * np.sin(t)
    inside = np.array([[edge - 2e-4, 0.0, radius + h]])
    outside = np.array([[edge + 2e-4, 0.0, radius + h]])
    assert not body_blocked(uv, lift, inside, STACK, 0.002)[0]  # on the normal it clears
    assert body_blocked(uv, lift, inside, STACK, 0.002, lag)[0]
    assert not body_blocked(uv, lift, outside, STACK, 0.002, lag)[0]
    # the tilted axis reaches (radius + margin) sin t below the body's start
    low = np.array([[0.02, 0.0, radius + 0.008 - 0.5 * 0.027 * np.sin(t)]])
    assert not body_blocked(uv, lift, low, STACK, 0.002)[0]
    assert body_blocked(uv, lift, low, STACK, 0.002, lag)[0]


def test_the_tilt_is_capped_and_a_flat_surface_keeps_the_plain_check() -> None:
    uv = np.zeros((1, 2))
    h = 0.06
    cap = 0.025 + 0.002 + h * np.sin(STACK_MAX_TILT_RAD)
    # R 3 cm: lag / R = 8 deg, capped at 4
    assert body_blocked(
        uv, _ball(0.03), np.array([[cap - 2e-4, 0, 0.03 + h]]), STACK, 0.002, 0.0042
    )[0]
    assert not body_blocked(
        uv, _ball(0.03), np.array([[cap + 2e-4, 0, 0.03 + h]]), STACK, 0.002, 0.0042
    )[0]
    # a plane does not turn: the lag adds nothing
    assert not body_blocked(uv, _flat, np.array([[0.0272, 0, h]]), STACK, 0.002, 0.0042)[0]
    assert body_blocked(uv, _flat, np.array([[0.0268, 0, h]]), STACK, 0.002, 0.0042)[0]


def test_bad_lag_or_cap_is_refused() -> None:
    uv, ko = np.zeros((1, 2)), np.ones((1, 3))
    with pytest.raises(PlanningError, match=r"axis_lag_m must be a finite length >= 0 m"):
        body_blocked(uv, _flat, ko, STACK, 0.002, -0.1)
    with pytest.raises(PlanningError, match=r"max_tilt_rad must be in \[0, pi/4\)"):
        body_blocked(uv, _flat, ko, STACK, 0.002, 0.004, max_tilt_rad=1.0)


class _Sphere:
    def __init__(self, centre: np.ndarray, radius: float) -> None:
        self.c, self.r = centre, radius

    def project(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = np.asarray(p, dtype=float) - self.c
        n = d / np.linalg.norm(d, axis=1, keepdims=True)
        return self.c + self.r * n, n


def _tilted(n: np.ndarray, t: float, k: int = 12) -> np.ndarray:
    """(k + 1, 3) the axis n and k axes tilted by t from it, evenly around it."""
    a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    phi = np.linspace(0.0, 2 * np.pi, k, endpoint=False)
    side = np.cos(phi)[:, None] * a + np.sin(phi)[:, None] * b
    return np.vstack([n, np.cos(t) * n + np.sin(t) * side])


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
    path = raster_path(cap, tool_radius=0.025, model=_Sphere(c, R), walls=wall, tool_body=STACK)
    p = path.positions[path.in_contact]
    assert len(p) > 20
    worst = np.inf
    for q in p:
        n = (q - c) / np.linalg.norm(q - c)  # the sphere's normal at the pad centre
        for axis in _tilted(n, min(STACK_MAX_TILT_RAD, STACK_AXIS_LAG_M / R)):
            dw = wall - q
            h = dw @ axis
            rho = np.linalg.norm(dw - h[:, None] * axis, axis=1)
            for r, lo, hi in STACK:
                m = (h >= lo) & (h <= hi)
                if m.any():
                    worst = min(worst, float((rho[m] - r).min()))
    assert worst >= WALL_CLEARANCE_M
