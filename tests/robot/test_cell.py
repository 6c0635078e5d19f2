"""Cell layout: workpiece parts as MuJoCo geometry, robot placement, bad input."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import robot
import workpieces
from robot.placement import target_samples


@pytest.mark.parametrize("name", workpieces.names())
def test_every_part_becomes_the_right_kind_of_geom(name):
    wp = workpieces.get(name)
    cell = robot.build_cell(wp)
    m = cell.model
    want = {
        "BoxPart": mujoco.mjtGeom.mjGEOM_BOX,
        "HeightFieldPart": mujoco.mjtGeom.mjGEOM_HFIELD,
        "SphereCapPart": mujoco.mjtGeom.mjGEOM_MESH,
    }
    assert sorted(cell.ids.workpiece_geoms.values()) == sorted(p.name for p in wp.parts)
    for g, part_name in cell.ids.workpiece_geoms.items():
        part = next(p for p in wp.parts if p.name == part_name)
        assert m.geom_type[g] == want[type(part).__name__]


def test_height_field_matches_the_seat_surface_at_its_grid_nodes(chair_cell):
    m, d = chair_cell.model, chair_cell.data
    part = workpieces.get("chair").parts[0]
    g = next(g for g, n in chair_cell.ids.workpiece_geoms.items() if n == part.name)
    h = m.geom_dataid[g]
    nrow, ncol = m.hfield_nrow[h], m.hfield_ncol[h]
    rx, ry, elev, _ = m.hfield_size[h]
    data = m.hfield_data[m.hfield_adr[h] : m.hfield_adr[h] + nrow * ncol].reshape(nrow, ncol)
    xs = d.geom_xpos[g][0] + np.linspace(-rx, rx, ncol)
    ys = d.geom_xpos[g][1] + np.linspace(-ry, ry, nrow)
    gx, gy = np.meshgrid(xs, ys)
    z = d.geom_xpos[g][2] + elev * data
    np.testing.assert_allclose(z, part.height(gx, gy), atol=1e-6)
    assert 2 * rx == pytest.approx(part.size_xy[0]) and 2 * ry == pytest.approx(part.size_xy[1])


def test_the_concave_seat_is_a_height_field_not_one_convex_mesh(chair_cell):
    types = {
        int(chair_cell.model.geom_type[g])
        for g, n in chair_cell.ids.workpiece_geoms.items()
        if n == "seat"
    }
    assert types == {int(mujoco.mjtGeom.mjGEOM_HFIELD)}


def test_box_needs_the_linear_track_and_the_chair_does_not(box_cell, chair_cell):
    assert box_cell.has_track and box_cell.model.nq == 8
    assert not chair_cell.has_track and chair_cell.model.nq == 7
    lo, hi = box_cell.base_pose.track_m
    assert lo < -0.7 and hi > 0.7  # the carriage spans the 1.6 m box


@pytest.mark.parametrize("fixture", ["chair_cell", "box_cell"])
def test_sampled_target_poses_are_reachable_from_the_chosen_base(fixture, request):
    cell = request.getfixturevalue(fixture)
    pts, nrm = target_samples(
        cell.workpiece, targets=(cell.workpiece.default_target,), spacing_m=0.05
    )
    # nearest-neighbour order so each IK warm-starts from a close pose
    order = np.lexsort((pts[:, 0], np.round(pts[:, 1], 2)))
    res = robot.reach_poses(cell, pts[order], nrm[order])
    assert res.reachable.all(), pts[order][~res.reachable]
    assert (res.q >= cell.ids.q_low - 1e-9).all() and (res.q <= cell.ids.q_high + 1e-9).all()


def test_region_lookup_names_the_protector_at_a_protector_point(box_cell):
    names = box_cell.region_at(np.array([[0.75, 0.175, 0.45], [0.0, 0.0, 0.43], [0.0, 0.0, 1.0]]))
    assert names.tolist() == ["protectors", "top", ""]


def test_base_pose_accepts_a_tuple_and_rejects_bad_ones():
    wp = workpieces.get("chair")
    cell = robot.build_cell(wp, base_pose=(0.0, -0.41, -0.275))
    assert cell.base_pose.xyz == (0.0, -0.41, -0.275)
    with pytest.raises(
        robot.RobotError,
        match=r"base_pose must be a BasePose or \(x, y, z\[, yaw_rad\]\); got 2 numbers",
    ):
        robot.build_cell(wp, base_pose=(0.0, 1.0))
    with pytest.raises(robot.RobotError, match=r"base_pose\.xyz must be 3 finite numbers"):
        robot.BasePose(xyz=(0.0, float("nan"), 0.0))
    with pytest.raises(robot.RobotError, match="track_m must be"):
        robot.BasePose(xyz=(0.0, 0.0, 0.0), track_m=(1.0, -1.0))


def test_a_base_out_of_reach_is_an_error_that_says_so():
    with pytest.raises(robot.RobotError, match="cannot reach the pad pose above the target centre"):
        robot.build_cell(workpieces.get("chair"), base_pose=(3.0, 3.0, 0.0))


def test_not_a_workpiece_is_rejected():
    with pytest.raises(robot.RobotError, match=r"workpiece must be a workpieces\.Workpiece"):
        robot.build_cell("chair")
