"""Placement of the robot for the poses the planner can produce (the test object's dome)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from scipy.spatial import cKDTree

import robot
import workpieces
from robot.arm import IIWA14, ToolSpec
from robot.placement import (
    D_MAX_M,
    D_MIN_M,
    PAD_CENTRE_INSET,
    arm_clearance,
    choose_base_pose,
    pad_centre_samples,
    target_samples,
    wrist_offset_m,
)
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


def test_arm_clearance_is_the_gap_from_the_elbow_up_upper_arm_to_a_point() -> None:
    # Shoulder at the origin, wrist 0.7 m ahead along y: the elbow-up arm is the triangle
    # with sides 0.42, 0.40, 0.7, its elbow above the shoulder-wrist line (law of cosines).
    a, b, dist = IIWA14.d_shoulder_elbow_m, IIWA14.d_elbow_wrist_m, 0.7
    alpha = np.arccos((a * a + dist * dist - b * b) / (2 * a * dist))
    u = np.array([0.0, np.cos(alpha), np.sin(alpha)])  # along the upper arm
    w = np.array([0.0, -np.sin(alpha), np.cos(alpha)])  # its normal in the vertical plane
    r = IIWA14.link_radius_m[3]
    p = 0.2 * u - 0.15 * w  # 0.15 m below the upper arm's axis, 0.2 m out from the shoulder
    tree = cKDTree(p[None, :])
    wrist = np.array([[0.0, dist, 0.0]])
    gap = arm_clearance(wrist, np.zeros(3), False, tree, n_steps=400)
    assert gap == pytest.approx(0.15 - r, abs=1e-3)
    # the same point above the upper arm (where an elbow-down arm would pass) is as far
    tree_up = cKDTree((0.2 * u + 0.15 * w)[None, :])
    assert arm_clearance(wrist, np.zeros(3), False, tree_up, n_steps=400) == pytest.approx(
        0.15 - r, abs=1e-3
    )
    # a point on the axis overlaps by the radius
    on_axis = cKDTree((0.2 * u)[None, :])
    assert arm_clearance(wrist, np.zeros(3), False, on_axis, n_steps=400) == pytest.approx(
        -r, abs=1e-3
    )


def test_the_box_base_keeps_the_upper_arm_off_the_front_edge_on_the_far_row(box_cell) -> None:
    # before: the only base keeping the reach margin on every target sample (rim included)
    # passed link 3 2.7 cm from the box's front-top edge on the far row (its IK posture),
    # and the simulated arm, straying under force control, grazed it on 4 of 20 hmd runs
    wp = box_cell.workpiece
    pts, nrm = pad_centre_samples(wp, inset_m=PAD_CENTRE_INSET * box_cell.tool.pad_radius_m)
    far = pts[:, 1] > pts[:, 1].max() - 0.01
    xs = np.linspace(pts[far, 0].min(), pts[far, 0].max(), 7)
    pick = [int(np.argmin(np.abs(pts[:, 0] - x) + 10 * (~far))) for x in xs]
    res = robot.reach_poses(box_cell, pts[pick], nrm[pick])
    assert res.reachable.all()
    m, d = box_cell.model, box_cell.data
    link3 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "link3_geom")
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "wp_0_body")
    gaps = []
    for q in res.q:
        d.qpos[box_cell.ids.qpos] = q
        mujoco.mj_kinematics(m, d)
        gaps.append(mujoco.mj_geomDistance(m, d, link3, body, 0.5, np.zeros(6)))
    box_cell.reset()
    assert min(gaps) >= 0.04, np.round(gaps, 4)


def test_the_chosen_bases_keep_the_reach_margin_on_every_pad_centre() -> None:
    for name in ("box", "chair"):
        wp = workpieces.get(name)
        tool = ToolSpec.of(wp.default_tool)
        base = choose_base_pose(wp, tool=tool)
        pts, nrm = pad_centre_samples(wp, inset_m=PAD_CENTRE_INSET * tool.pad_radius_m)
        wrist = pts + nrm * wrist_offset_m(tool)
        shoulder = np.array(base.xyz) + np.array([0.0, 0.0, IIWA14.d_base_shoulder_m])
        d = wrist - shoulder
        if base.track_m is not None:
            d[:, 0] = 0.0
        dist = np.linalg.norm(d, axis=1)
        assert dist.max() <= D_MAX_M - 0.04 and dist.min() >= D_MIN_M + 0.04, name
