"""The rim inset measured on the surface (planning.room.surface_inset) against a sphere's chords."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Point, box

from planning.room import surface_inset

R = 0.06  # sphere radius
THETA_RIM = math.radians(70.0)  # the rim's polar angle (the test object's dome: 70 deg)
RHO_RIM = R * math.sin(THETA_RIM)


def sphere_lift(uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Plane (x, y) -> the point of the sphere's cap above it and its outward normal."""
    uv = np.asarray(uv, dtype=float)
    z = np.sqrt(np.maximum(R**2 - (uv**2).sum(axis=1), 0.0))
    p = np.column_stack([uv, z])
    return p, p / R


def flat_lift(uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    uv = np.asarray(uv, dtype=float)
    return np.column_stack([uv, np.zeros(len(uv))]), np.tile([0.0, 0.0, 1.0], (len(uv), 1))


def test_the_room_is_the_disc_whose_chord_to_the_rim_is_the_inset() -> None:
    # A point at polar angle t lies 2 R sin((THETA_RIM - t) / 2) (3D) from the nearest rim
    # point (same azimuth): the room at inset d is the disc of radius R sin(THETA_RIM - 2 asin(d / 2R)).
    rim = Point(0.0, 0.0).buffer(RHO_RIM, 256)
    room = surface_inset(rim, sphere_lift, np.array([0.0, 0.0, 1.0]), tool_radius=0.025)
    assert room is not None
    cell = 0.025 / 8
    for d in (0.005, 0.02, 0.03):
        rho = R * math.sin(THETA_RIM - 2.0 * math.asin(d / (2.0 * R)))
        got = room(d)
        # the room is a union of grid cells: its radius within one cell of the disc's
        assert math.sqrt(got.area / math.pi) == pytest.approx(rho, abs=cell)
        assert got.centroid.distance(Point(0.0, 0.0)) < cell
        # ... wider than the plane's inset of the rim by d (the tilted rim: chords are longer)
        assert rho > RHO_RIM - d
    assert room(R * 3).is_empty


def test_a_flat_region_keeps_the_planes_inset() -> None:
    outline = box(-0.05, -0.04, 0.05, 0.04)
    assert surface_inset(outline, flat_lift, np.array([0.0, 0.0, 1.0]), 0.025) is None
