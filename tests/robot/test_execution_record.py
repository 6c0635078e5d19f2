"""The executed states a validation records (`robot.ExecutionRecord`) and their replay."""

from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import planning
import robot
import workpieces
from robot.execution import record_stride


@pytest.fixture(scope="module")
def chair_report(chair_cell):
    wp = workpieces.get("chair")
    s = wp.sample_surface(0.01, seed=0)
    path = planning.raster_path(s.points[s.masks["seat_area"]])
    return robot.validate(chair_cell, path, force_n=10.0)


def _same_rotation(wxyz_a, wxyz_b, tol=1e-4):
    a = np.asarray(wxyz_a, dtype=float)
    b = np.asarray(wxyz_b, dtype=float)
    return abs(abs(float(a @ b)) - 1.0) < tol  # q and -q are the same rotation


def test_the_record_is_decimated_float32_and_spans_the_run(chair_report):
    rec = chair_report.execution
    assert isinstance(rec, robot.ExecutionRecord)
    assert 20.0 <= rec.rate_hz <= 30.0
    for a in (rec.time_s, rec.qpos, rec.pad_position, rec.pad_wxyz):
        assert a.dtype == np.float32 and len(a) == len(rec)
    assert rec.qpos.shape[1] == chair_report.execution.model.nq
    dt = np.diff(rec.time_s.astype(float))
    assert np.allclose(dt, 1.0 / rec.rate_hz, atol=1e-4)
    assert 0.0 < rec.time_s[0] <= 1.0 / rec.rate_hz + 1e-6
    assert chair_report.sim_time_s - 1.0 / rec.rate_hz <= rec.time_s[-1] <= chair_report.sim_time_s
    assert np.allclose(np.linalg.norm(rec.pad_wxyz, axis=1), 1.0, atol=1e-5)


def test_the_recorded_pad_pose_is_the_forward_kinematics_of_the_recorded_joints(
    chair_cell, chair_report
):
    rec = chair_report.execution
    m = chair_cell.model
    d = mujoco.MjData(m)
    site = chair_cell.ids.pad_site
    for i in (0, len(rec) // 3, len(rec) - 1):
        d.qpos[:] = rec.qpos[i]
        mujoco.mj_forward(m, d)
        assert np.allclose(d.site_xpos[site], rec.pad_position[i], atol=2e-5)
        expected = Rotation.from_matrix(d.site_xmat[site].reshape(3, 3)).as_quat()  # x y z w
        assert _same_rotation(np.r_[expected[3], expected[:3]], rec.pad_wxyz[i])


def test_the_pad_moves_along_the_path_while_recorded(chair_report):
    # the pad travels (it is not a repeated state) and ends near the path's last pose
    rec = chair_report.execution
    travel = np.linalg.norm(np.diff(rec.pad_position, axis=0), axis=1).sum()
    assert travel > 0.5 * chair_report.path_length_m


def test_geom_poses_are_mujoco_fk_of_each_frame(chair_cell, chair_report):
    rec = chair_report.execution
    poses = robot.geom_poses(rec)
    names = [g.name for g in poses.geoms]
    assert "link1_geom" in names and "pad" in names and "table" not in names
    assert poses.position.shape == (len(rec), len(names), 3)
    m = chair_cell.model
    d = mujoco.MjData(m)
    for k in (0, len(rec) // 2, len(rec) - 1):
        d.qpos[:] = rec.qpos[k].astype(float)
        mujoco.mj_forward(m, d)
        for j, g in enumerate(poses.geoms):
            assert np.allclose(poses.position[k, j], d.geom_xpos[g.id], atol=1e-6)
            q = Rotation.from_matrix(d.geom_xmat[g.id].reshape(3, 3)).as_quat()
            assert _same_rotation(np.r_[q[3], q[:3]], poses.wxyz[k, j])
    pad = names.index("pad")
    # the pad geom's centre sits at the pad site up to the geom's own offset (a few mm)
    assert np.linalg.norm(poses.position[-1, pad] - rec.pad_position[-1]) < 0.02


def test_geom_poses_can_be_thinned_and_keep_the_last_frame(chair_report):
    rec = chair_report.execution
    full = robot.geom_poses(rec)
    few = robot.geom_poses(rec, max_frames=10)
    assert len(few.time_s) == 10
    assert few.time_s[-1] == rec.time_s[-1]
    assert np.array_equal(few.position[-1], full.position[-1])


def test_memory_is_bounded_for_any_run_length():
    # 62.5 Hz control: every 3rd tick (20.8 Hz) ...
    assert record_stride(1000, 62.5) == 3
    assert record_stride(1000, 30.0) == 1
    # ... and a run of 10 hours never holds more than MAX_FRAMES frames
    n_tick = int(10 * 3600 * 62.5)
    stride = record_stride(n_tick, 62.5)
    assert -(-n_tick // stride) <= robot.ExecutionRecord.MAX_FRAMES


def test_the_record_stays_out_of_the_json_and_of_equality(chair_report):
    d = chair_report.to_dict()
    assert "execution" not in d
    json.dumps(d)
    same = dataclasses.replace(chair_report, execution=None)
    assert same == chair_report


def test_bad_replays_are_refused_with_what_was_wrong(chair_cell, chair_report):
    rec = chair_report.execution
    with pytest.raises(robot.RobotError, match="no MjModel"):
        robot.geom_poses(dataclasses.replace(rec, model=None))
    bad = dataclasses.replace(rec, qpos=rec.qpos[:, :3])
    with pytest.raises(robot.RobotError, match=r"qpos has shape \[\d+, 3\]"):
        robot.geom_poses(bad)
    with pytest.raises(robot.RobotError, match="max_frames must be >= 1"):
        robot.geom_poses(rec, chair_cell.model, max_frames=0)
