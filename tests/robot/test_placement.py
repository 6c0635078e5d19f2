"""Placement of the robot for the poses the planner can produce (the test object's dome)."""

from __future__ import annotations

import numpy as np
import pytest

import robot
import workpieces
from robot.placement import PAD_CENTRE_INSET, pad_centre_samples, target_samples
from workpieces.test_object import DOME_HEIGHT_M, DOME_RADIUS_M, QX, QY

R, H = DOME_RADIUS_M, DOME_HEIGHT_M
CENTRE = np.array([QX / 2, -QY / 2, 0.04 + H - R])
RIM_DEG = np.degrees(np.arccos((R - H) / R))  # 70.5°: the normal's tilt at the dome's rim


def _tilt_deg(n: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(n[:, 2], -1, 1)))


@pytest.fixture(scope="module")
def cap_cell() -> robot.WorkCell:
    # before: RobotError, "no robot placement reaches every point of 'sphere_cap'"
    return robot.build_cell(workpieces.get("test_object"), target="sphere_cap")


def test_pad_centres_keep_the_inset_from_the_dome_rim() -> None:
    wp = workpieces.get("test_object")
    inset = PAD_CENTRE_INSET * 0.025  # the detail pad's radius
    _, all_n = target_samples(wp, targets=("sphere_cap",))
    pts, nrm = pad_centre_samples(wp, targets=("sphere_cap",), inset_m=inset)
    assert _tilt_deg(all_n).max() > 68.0  # the region's own samples reach the rim
    # a pad centre inset (chord) from the rim lies at most 2 asin(inset / 2R) below it; the
    # rim is known from samples half the inset apart, so up to that much more may stay
    limit = RIM_DEG - np.degrees(2 * np.arcsin((inset - 0.5 * inset) / (2 * R)))
    assert _tilt_deg(nrm).max() <= limit
    assert len(pts) >= 10


def test_a_region_with_nothing_outside_it_keeps_every_sample() -> None:
    g = np.mgrid[0:0.2:0.01, 0:0.2:0.01].reshape(2, -1).T
    wp = workpieces.UserWorkpiece(
        "plate", np.column_stack([g, np.zeros(len(g))]), ["target"] * len(g)
    )
    a, _ = target_samples(wp)
    b, _ = pad_centre_samples(wp, inset_m=0.02)
    assert len(a) == len(b)


def test_the_most_tilted_plannable_poses_on_the_dome_are_reachable(cap_cell) -> None:
    # pad centres 20 mm (the raster's inset r (1 - overlap)) of arc below the rim, all around
    theta = np.radians(RIM_DEG) - 0.8 * 0.025 / R
    phi = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    n = np.column_stack(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.full(12, np.cos(theta))]
    )
    res = robot.reach_poses(cap_cell, CENTRE + R * n, n)
    assert res.reachable.all(), np.degrees(phi[~res.reachable])
