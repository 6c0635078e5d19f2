"""The path IK keeps a wrist that homes near its singularity bent away from it (robot.ik)."""

from __future__ import annotations

import numpy as np
import pytest

import robot
import workpieces
from robot.ik import WRIST_BEND_MIN_RAD, WRIST_BEND_RAD, reach_poses, wrist_posture
from workpieces.test_object import DOME_HEIGHT_M, DOME_RADIUS_M, QX, QY

R = DOME_RADIUS_M
CENTRE = np.array([QX / 2, -QY / 2, 0.04 + DOME_HEIGHT_M - R])


def test_wrist_posture_bends_only_a_nearly_straight_wrist_the_way_it_leans() -> None:
    q = np.array([0.1, 1.2, 0.0, -1.9, 0.1, -0.23, 0.0])
    out, bent = wrist_posture(q)
    assert bent and out[5] == -WRIST_BEND_RAD
    np.testing.assert_array_equal(np.delete(out, 5), np.delete(q, 5))
    q2 = q.copy()
    q2[5] = 1.2
    out2, bent2 = wrist_posture(q2)
    assert not bent2 and np.array_equal(out2, q2)
    track = np.r_[0.3, q]  # a linear track first: A6 is still the last but one
    assert wrist_posture(track)[0][-2] == -WRIST_BEND_RAD


@pytest.fixture(scope="module")
def cap_cell() -> robot.WorkCell:
    return robot.build_cell(workpieces.get("test_object"), target="sphere_cap")


def test_a_pass_over_the_dome_keeps_the_wrist_bent(cap_cell) -> None:
    # The arm on its pedestal homes with a nearly straight wrist; a pass across the dome
    # 13 mm in front of its top (a planned pass, pad normals tilting -30..35 deg along it)
    # took A6 through 0 (min |A6| 0.014 rad: A5 and A7 aligned). With hold_wrist every pose
    # is reached with the wrist bent by more than WRIST_BEND_MIN_RAD.
    assert abs(cap_cell.q_home[-2]) < WRIST_BEND_MIN_RAD
    x = np.linspace(-0.03, 0.035, 14)
    dy = -0.013
    p = np.column_stack([CENTRE[0] + x, np.full_like(x, CENTRE[1] + dy), np.zeros_like(x)])
    p[:, 2] = CENTRE[2] + np.sqrt(R**2 - x**2 - dy**2)
    n = (p - CENTRE) / R
    free = reach_poses(cap_cell, p, n, q0=cap_cell.q_home)
    held = reach_poses(cap_cell, p, n, q0=cap_cell.q_home, hold_wrist=True)
    assert free.reachable.all() and np.abs(free.q[:, -2]).min() < 0.1
    assert held.reachable.all()
    assert np.abs(held.q[:, -2]).min() > WRIST_BEND_MIN_RAD
