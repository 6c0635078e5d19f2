"""S3: the validation replayed from the report's recorded MuJoCo states (no browser)."""

from __future__ import annotations

import dataclasses
import math
import time

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from web_sessions import Calls

import planning
import robot
import workpieces
from interfaces import get_condition
from interfaces.participant import View
from interfaces.web import BrowserParticipant, Tokens, WebServer
from interfaces.web import scene as sc


@pytest.fixture(scope="module")
def chair():
    wp = workpieces.get("chair")
    cell = robot.build_cell(wp)
    s = wp.sample_surface(0.01, seed=0)
    path = planning.raster_path(s.points[s.masks["seat_area"]])
    report = robot.validate(cell, path, force_n=10.0)
    return cell, s.points, path, report


def test_the_animation_frames_are_the_records_states(chair):
    cell, pts, _, report = chair
    rec = report.execution
    centre = pts.mean(axis=0)
    anim = sc.arm_animation(rec, centre)
    assert len(anim) == len(rec)  # fewer than max_frames: every recorded frame
    # the pad trace is the record's pad positions, in the centred frame
    assert np.allclose(anim.pad_trace[-1] + centre, rec.pad_position[-1], atol=1e-6)
    assert np.allclose(anim.pad_trace + centre, rec.pad_position, atol=1e-6)
    # the arm drawn at frame k is MuJoCo's forward kinematics of qpos_k
    m, d = cell.model, mujoco.MjData(cell.model)
    ids = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g): g for g in range(m.ngeom)}
    for k in (0, len(rec) // 2, len(rec) - 1):
        d.qpos[:] = rec.qpos[k]
        mujoco.mj_forward(m, d)
        for j, name in enumerate(anim.names):
            g = ids[name]
            assert np.allclose(anim.position[k, j] + centre, d.geom_xpos[g], atol=1e-5)
            x, y, z, w = Rotation.from_matrix(d.geom_xmat[g].reshape(3, 3)).as_quat()
            assert abs(abs(float(np.dot(anim.wxyz[k, j], (w, x, y, z)))) - 1.0) < 1e-4
    assert {"link1_geom", "link7_geom", "sander_geom", "pad"} <= set(anim.names)
    assert anim.frame_at(-1.0) == 0 and anim.frame_at(1e9) == len(anim) - 1


def test_a_long_record_is_thinned_to_max_frames_keeping_both_ends(chair):
    _, pts, _, report = chair
    rec = report.execution
    anim = sc.arm_animation(rec, pts.mean(axis=0), max_frames=25)
    assert len(anim) == 25
    assert anim.time_s[0] == rec.time_s[0] and anim.time_s[-1] == rec.time_s[-1]
    with pytest.raises(ValueError, match="max_frames must be >= 2"):
        sc.arm_animation(rec, pts.mean(axis=0), max_frames=1)
    empty = dataclasses.replace(rec, time_s=rec.time_s[:0], qpos=rec.qpos[:0])
    with pytest.raises(ValueError, match="no frames"):
        sc.arm_animation(empty, pts.mean(axis=0))


@pytest.mark.parametrize(
    "shape, size, volume",
    [
        ("cylinder", (0.05, 0.1, 0.0), math.pi * 0.05**2 * 0.2),
        ("capsule", (0.05, 0.1, 0.0), math.pi * 0.05**2 * 0.2 + 4 / 3 * math.pi * 0.05**3),
        ("sphere", (0.05, 0.0, 0.0), 4 / 3 * math.pi * 0.05**3),
        ("box", (0.05, 0.1, 0.02), 0.1 * 0.2 * 0.04),
    ],
)
def test_geom_meshes_are_closed_outward_and_of_the_shapes_volume(shape, size, volume):
    v, f = sc.geom_mesh(shape, size)
    a, b, c = (v[f[:, i]].astype(float) for i in range(3))
    signed = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
    # 16-gon sections: within 5 % of the smooth solid, and positive (outward faces)
    assert signed == pytest.approx(volume, rel=0.05)
    edges = np.sort(np.r_[f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]], axis=1)
    _, count = np.unique(edges, axis=0, return_counts=True)
    assert set(count.tolist()) == {2}  # every edge shared by two triangles: closed
    with pytest.raises(ValueError, match="cannot draw a geom of shape 'plane'"):
        sc.geom_mesh("plane", size)


@pytest.fixture
def participant():
    server = WebServer(Tokens("P01"))
    bp = BrowserParticipant(server, poll_s=0.02, replay_s=2.0)
    pool = Calls()
    yield server, bp, pool
    try:
        pool.end(bp)  # a call a failed test left waiting
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
        server.stop()


def _s3(bp, pool, chair, condition):
    _, pts, path, report = chair
    view = View(
        "plan_validate",
        get_condition(condition),
        np.empty((0, 3)),
        object_points=pts,
        path=path,
        validation=report,
    )
    fut = pool.submit(bp.approve, view)
    t0 = time.monotonic()
    while bp.page.get("step") != "plan_validate":
        assert time.monotonic() - t0 < 10, bp.page
        time.sleep(0.01)
    return fut


def test_s3_draws_the_arm_from_the_report_and_moves_it(participant, chair):
    server, bp, pool = participant
    fut = _s3(bp, pool, chair, "T-T")
    anim = bp._arm
    assert anim is not None and "trace" in bp._handles
    link = bp._handles["arm/link7_geom"]
    j = anim.names.index("link7_geom")
    seen = set()
    t0 = time.monotonic()
    while len(seen) < 3 and time.monotonic() - t0 < 10:
        p = np.asarray(link.position)
        # the handle is always at one of the replay's frames, and the frames advance
        match = np.flatnonzero(np.abs(anim.position[:, j] - p).max(axis=1) < 1e-6)
        assert len(match), p
        seen.add(int(match[0]))
        time.sleep(0.1)
    assert len(seen) >= 3
    server.participant_actions.put({"type": "action", "name": "approve", "seq": bp.page["seq"]})
    assert fut.result(timeout=10) is True
    assert not [n for n in bp._handles if n.startswith("arm/") or n == "trace"]


def test_the_headset_approves_only_when_the_display_is_the_hmd(participant, chair):
    server, bp, pool = participant
    fut = _s3(bp, pool, chair, "T-T")  # tablet display: the headset's decision is ignored
    bp.put_input(True)
    time.sleep(0.3)
    assert not fut.done()
    server.participant_actions.put({"type": "action", "name": "reject", "seq": bp.page["seq"]})
    assert fut.result(timeout=10) is False
    hmd = next(n for n in ("H-H", "R-H") if get_condition(n).feedback_display == "hmd")
    fut = _s3(bp, pool, chair, hmd)
    bp.put_input(False)
    assert fut.result(timeout=10) is False
