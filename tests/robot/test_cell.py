"""Cell layout: workpiece parts as MuJoCo geometry, robot placement, bad input."""

from __future__ import annotations

import dataclasses
import re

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
    with pytest.raises(
        robot.RobotError, match="cannot reach the pad pose above the target centre"
    ) as e:
        robot.build_cell(workpieces.get("chair"), base_pose=(3.0, 3.0, 0.0))
    msg = str(e.value)
    # how far: the seat centre (~(0.11, 0, 0.2)) is ~4.2 m from a shoulder at (3, 3, 0.36)
    far = float(re.search(r"its wrist would be ([0-9.]+) m beyond the arm's 0\.82 m reach", msg)[1])
    assert 3.0 < far < 3.6
    # and what the user can change
    for hint in (
        "move the base_pose or the workpiece closer",
        "linear track",
        "seat, seat_area",
        "base_pose=None",
    ):
        assert hint in msg


def test_a_workpiece_no_layout_reaches_names_the_target_how_far_and_what_to_change():
    # a 0.6 x 2.4 m slab: even on the linear track (x), its far edge stays out of reach in y
    g = np.mgrid[-0.3:0.3:0.02, -1.2:1.2:0.02].reshape(2, -1).T
    pts = np.column_stack([g, np.full(len(g), 0.05)])
    slab = workpieces.UserWorkpiece("deep_slab", pts, np.full(len(pts), "target"))
    with pytest.raises(
        robot.RobotError, match="no robot placement reaches every point of 'target'"
    ) as e:
        robot.build_cell(slab)
    msg = str(e.value)
    short = float(
        re.search(r"'target' reaches ([0-9.]+) m beyond the arm's 0\.78 m working reach", msg)[1]
    )
    # the base stands >= 0.21 m in front of the near edge (y = -1.2), the far edge is y = 1.18:
    # >= 2.59 m away in y, against a working reach of 0.82 - 0.04 m
    assert short >= 2.59 - 0.78 - 0.01
    assert (
        "choose a smaller region" in msg
        and "move or turn the workpiece" in msg
        and "track_m" in msg
    )


def test_the_cell_is_placed_and_homed_for_the_target_it_is_given():
    wp = workpieces.get("test_object")
    cell = robot.build_cell(wp, target="flat_top")
    pad = cell.data.site_xpos[cell.ids.pad_site]
    # home hovers 8 cm above the flat top's centre (the block's top, centre (-0.07, -0.065, 0.10))
    np.testing.assert_allclose(pad, [-0.07, -0.065, 0.18], atol=0.01)
    with pytest.raises(
        robot.RobotError,
        match=r"unknown target region 'seat' of workpiece 'test_object'; known targets: flat_top, slope",
    ):
        robot.build_cell(wp, target="seat")


def test_not_a_workpiece_is_rejected_naming_what_it_lacks():
    with pytest.raises(
        robot.RobotError,
        match=r"workpiece must be a workpieces\.WorkpieceLike .*got str, which lacks name, size_m, parts",
    ):
        robot.build_cell("chair")


def test_a_part_type_the_cell_cannot_build_is_named():
    from robot.workpiece_mjcf import part_xml

    @dataclasses.dataclass(frozen=True)
    class Torus:
        name: str = "ring"

    with pytest.raises(
        robot.RobotError,
        match=r"part 'ring' has unsupported type Torus; the cell supports BoxPart, HeightFieldPart, SphereCapPart",
    ):
        part_xml(Torus(), 0)  # type: ignore[arg-type]
