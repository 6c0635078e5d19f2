"""Virtual validation of ToolPaths on the simulated cell."""

from __future__ import annotations

import dataclasses
import json
import types

import numpy as np
import pytest

import planning
import robot
import workpieces


def _samples(wp):
    return wp.sample_surface(0.01, seed=0)


@pytest.fixture(scope="module")
def chair_path():
    wp = workpieces.get("chair")
    s = _samples(wp)
    return planning.raster_path(s.points[s.masks["seat_area"]])


@pytest.fixture(scope="module")
def chair_report(chair_cell, chair_path):
    return robot.validate(chair_cell, chair_path, force_n=10.0)


def test_the_chair_path_is_reachable_and_tracked_with_the_commanded_force(chair_report):
    r = chair_report
    assert r.reachable and r.unreachable_indices == ()
    assert r.force_mean_n == pytest.approx(10.0, abs=0.5)
    assert r.force_mean_contact_solver_n == pytest.approx(r.force_mean_n, abs=0.5)
    assert 5.0 < r.force_min_n <= r.force_max_n < 20.0
    assert r.contact_fraction > 0.98
    assert r.tracking_error_mean_m < 0.005 and r.tracking_error_max_m < 0.015
    assert not r.collision and not r.excluded_contact
    # at 50 mm/s the joints move far below the iiwa's speed limits
    assert 0.0 < r.joint_speed_max_fraction < 0.5


def test_the_executed_chair_path_covers_the_target(chair_report, chair_path):
    # Independent expectation: the planned path's own coverage of the same dense samples.
    wp = workpieces.get("chair")
    s = wp.sample_surface(0.005, seed=0)
    planned = planning.coverage(
        chair_path,
        s.points,
        np.asarray(s.masks["seat_area"], bool),
        tool_radius=0.0625,
        area_per_point_m2=s.area_per_point_m2,
        normals=s.normals,
    )
    assert chair_report.coverage >= 0.97
    assert chair_report.coverage == pytest.approx(planned.target_fraction, abs=0.02)


def test_the_report_is_json_safe(chair_report):
    d = json.loads(json.dumps(chair_report.to_dict()))
    assert d["reachable"] is True and d["ok"] is True
    assert d["failed_checks"] == [] and d["failure_reasons"] == [] and d["tool"] == "orbital125"
    assert d["force_commanded_n"] == 10.0
    assert d["sim_time_s"] > 0 and d["wall_time_s"] > 0


def _box_corner_path(*, keep_out: bool):
    wp = workpieces.get("box")
    s = _samples(wp)
    region = s.masks["top"] & (s.points[:, 0] > 0.5)
    ko = s.points[s.masks["protectors"]] if keep_out else None
    return planning.raster_path(s.points[region], keep_out=ko)


def test_on_the_box_the_planned_path_keeps_off_the_protectors(box_cell):
    r = robot.validate(box_cell, _box_corner_path(keep_out=True), feed_m_s=0.15)
    assert r.reachable
    assert not r.excluded_contact
    assert not any(c.kind == "excluded_region" for c in r.collisions)
    assert r.force_mean_n == pytest.approx(10.0, abs=1.0)


def test_a_path_over_a_protector_is_reported_with_where(box_cell):
    r = robot.validate(box_cell, _box_corner_path(keep_out=False), feed_m_s=0.15)
    assert r.excluded_contact and not r.ok
    assert r.failed_checks == ("collision", "excluded_region")
    assert [x.split(":")[0] for x in r.failure_reasons] == list(r.failed_checks)
    hits = [c for c in r.collisions if c.kind == "excluded_region"]
    assert hits and all("protectors" in c.what for c in hits)
    protectors = np.array([[0.75, 0.175], [0.75, -0.175]])
    for c in hits:  # every reported point lies on one of the +x protectors (10 cm squares)
        assert np.min(np.abs(protectors - np.array(c.position[:2])).max(axis=1)) <= 0.05 + 1e-3
    # Riding over a raised protector, the sander body beside the pad touches its edge: a
    # robot–environment collision, reported once per contact period, at the protector.
    env = [c for c in r.collisions if c.kind == "robot_environment"]
    assert r.collision and 0 < len(env) <= r.n_collision_steps
    assert all(c.what.startswith("sander_geom–wp_") and "protector" in c.what for c in env)
    for c in env:
        assert np.min(np.abs(protectors - np.array(c.position[:2])).max(axis=1)) <= 0.05 + 1e-3


def test_a_feed_too_fast_for_the_joints_fails_the_joint_speed_check(chair_cell, chair_path):
    # 10 m/s along the seat raster, timed from the feed alone: the joints would have to turn
    # several times faster than the iiwa's datasheet speeds (75-135 deg/s), so the report is
    # not ok and names the check, the joint, when and where.
    piece = _sub(chair_path, slice(0, 40))
    r = robot.validate(chair_cell, piece, feed_m_s=10.0, joint_speed_fraction=None)
    assert r.joint_speed_max_fraction > 1.0 and 1 <= r.joint_speed_worst_joint <= 7
    assert not r.ok and "joint_speed" in r.failed_checks
    assert set(r.failed_checks) <= set(robot.CHECKS)
    assert 0 <= r.joint_speed_worst_pose < r.n_poses - 1
    assert r.joint_speed_worst_move in planning.MOVE_KINDS
    assert 0.0 < r.joint_speed_worst_time_s <= r.sim_time_s
    assert r.slowed_segments == 0 and r.feed_achieved_m_s == pytest.approx(10.0)
    reason = r.failure_reasons[r.failed_checks.index("joint_speed")]
    assert f"joint A{r.joint_speed_worst_joint} moved" in reason and "lower the feed" in reason
    assert f"pose {r.joint_speed_worst_pose}" in reason
    d = json.loads(json.dumps(r.to_dict()))
    assert d["ok"] is False and "joint_speed" in d["failed_checks"]
    # the same piece at the path's own feed (50 mm/s) passes every check
    assert robot.validate(chair_cell, piece).failed_checks == ()


def test_a_feed_too_fast_is_slowed_to_the_joint_limits_and_reported(chair_cell, chair_path):
    # With the default timing the reference is stretched wherever a joint would pass 0.8 of
    # its limit: the run stays within the limits, the report says the feed achieved in
    # contact is far below the commanded 10 m/s, and joint_speed fails for that. Independent bound: no joint of any slowed
    # segment is faster than 0.8 x its limit in the reference, so the feed achieved is at most
    # the in-contact length over the time the largest joint move needs.
    piece = _sub(chair_path, slice(0, 40))
    r = robot.validate(chair_cell, piece, feed_m_s=10.0)
    assert r.joint_speed_max_fraction <= 1.0
    assert r.failed_checks == ("joint_speed",)
    (reason,) = r.failure_reasons
    assert "the feed in contact drops to" in reason and "lower the feed" in reason
    assert r.feed_reduced and r.feed_achieved_m_s < 1.0 and r.slowed_segments > 0
    from robot.arm import IIWA14
    from robot.ik import reach_poses

    q = reach_poses(chair_cell, piece.positions, piece.normals, q0=chair_cell.q_home).q[:, -7:]
    need = (np.abs(np.diff(q, axis=0)) / (0.8 * np.array(IIWA14.joint_velocity_rad_s))).max(1)
    on = piece.in_contact[:-1] & piece.in_contact[1:]
    length = np.linalg.norm(np.diff(piece.positions, axis=0), axis=1)
    assert r.feed_achieved_m_s <= length[on].sum() / need[on].sum() * (1 + 1e-6)
    assert r.joint_speed_limit_fraction == 0.8
    assert r.to_dict()["feed_reduced"] is True


def _pass_speed_ok(report):
    assert report.reachable and not report.collision
    assert report.joint_speed_max_fraction <= 1.0, report.failure_reasons
    assert report.ok, report.failure_reasons


def test_the_chair_seat_path_at_the_default_feed_keeps_the_joints_within_limits(
    chair_cell, chair_path
):
    r = robot.validate(chair_cell, chair_path)
    _pass_speed_ok(r)
    # the planned seat is smooth: the feed is kept (within 10 %) on the passes
    assert r.feed_achieved_m_s == pytest.approx(chair_path.feed_m_s, rel=0.1)


def test_a_strip_of_the_box_top_at_the_default_feed_keeps_the_joints_within_limits(box_cell):
    wp = workpieces.get("box")
    s = _samples(wp)
    x = s.points[:, 0]
    region = s.masks["top"] & (x > 0.25) & (x < 0.45)
    path = planning.raster_path(s.points[region])
    r = robot.validate(box_cell, path)
    _pass_speed_ok(r)


def _rough_normals(path, deg, seed):
    """The path with its contact normals tilted along the feed by N(0, deg) degrees: the
    pose-to-pose normal noise of a seat reconstructed from a scan (10-25 deg in places)."""
    rng = np.random.default_rng(seed)
    n, t = np.asarray(path.normals, float), np.asarray(path.tangents, float)
    a = np.deg2rad(deg) * rng.standard_normal(len(n)) * np.asarray(path.in_contact)
    n2 = np.cos(a)[:, None] * n + np.sin(a)[:, None] * t
    return dataclasses.replace(path, normals=n2 / np.linalg.norm(n2, axis=1, keepdims=True))


def test_rough_normals_no_longer_drive_the_joints_past_their_limits(chair_cell, chair_path):
    # Before: a tilt damping of 1.5 N·m·s/rad and timing from the feed alone let the pad's
    # tilt ring in contact, and the joints overshot (0.95-1.6 x their limits on these paths).
    # Now every run is within the limits, the median well inside, each below the old figure.
    from robot.controllers import ImpedanceGains

    old_gains = ImpedanceGains(rot_damping_nms_rad=1.5)
    new, old = [], []
    for seed in (0, 1, 2):
        p = _rough_normals(chair_path, 6.0, seed)
        r = robot.validate(chair_cell, p)
        new.append(r.joint_speed_max_fraction)
        old.append(
            robot.validate(
                chair_cell, p, joint_speed_fraction=None, impedance=old_gains
            ).joint_speed_max_fraction
        )
        assert r.ok, r.failure_reasons
        assert r.feed_achieved_m_s == pytest.approx(p.feed_m_s, rel=0.1)
    assert np.median(new) < 0.8
    assert all(a < b for a, b in zip(new, old, strict=True)), (new, old)


def test_the_speed_options_are_checked(chair_cell, chair_path):
    with pytest.raises(robot.RobotError, match="joint_speed_fraction must be in"):
        robot.validate(chair_cell, chair_path, joint_speed_fraction=1.5)
    with pytest.raises(robot.RobotError, match="joint_accel_time_s must be > 0"):
        robot.validate(chair_cell, chair_path, joint_accel_time_s=0.0)


def _sub(path, sl):
    """A piece of a ToolPath (same fields, sliced)."""
    f = {
        k: getattr(path, k)[sl]
        for k in ("positions", "normals", "tangents", "pass_index", "in_contact", "move")
    }
    return dataclasses.replace(path, **f)


def test_a_pose_put_out_of_reach_is_reported_with_its_index(chair_cell, chair_path):
    piece = _sub(chair_path, slice(0, 10))
    pos = piece.positions.copy()
    pos[6] = pos[6] + np.array([0.0, 1.5, 0.0])  # 1.5 m further away from the base
    far = dataclasses.replace(piece, positions=pos)
    r = robot.validate(chair_cell, far, feed_m_s=0.5)
    assert not r.reachable and not r.ok
    assert r.failed_checks[0] == "reach"
    assert "1 of 10 poses are out of the arm's reach (first at pose 6" in r.failure_reasons[0]
    assert r.unreachable_indices == (6,)
    np.testing.assert_allclose(r.unreachable_positions[0], pos[6])


def test_ik_respects_joint_limits_and_rejects_a_far_pose(chair_cell):
    res = robot.reach_poses(
        chair_cell,
        np.array([[0.1, 0.0, 0.21], [0.1, 2.0, 0.21]]),
        np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]),
    )
    assert res.reachable.tolist() == [True, False]
    assert (res.q >= chair_cell.ids.q_low - 1e-9).all() and (
        res.q <= chair_cell.ids.q_high + 1e-9
    ).all()
    assert res.position_error_m[0] < 1e-3 and res.position_error_m[1] > 0.5


def _raw(positions, normals=None):
    p = np.asarray(positions, float)
    return types.SimpleNamespace(
        positions=p, normals=np.tile([0.0, 0.0, 1.0], (len(p), 1)) if normals is None else normals
    )


@pytest.mark.parametrize("force", [0.0, -5.0, float("nan")])
def test_a_tool_force_that_is_not_positive_is_rejected(chair_cell, chair_path, force):
    with pytest.raises(robot.RobotError, match="force_n must be a tool force > 0 N"):
        robot.validate(chair_cell, chair_path, force_n=force)


def test_an_object_that_only_looks_like_a_path_is_refused_naming_its_type(chair_cell):
    # NaN or missing poses cannot reach the robot: a ToolPath refuses them when it is built
    # (tests/planning), and the robot takes nothing else.
    p = np.array([[0.1, 0.0, 0.21], [0.12, 0.0, 0.21]])
    with pytest.raises(
        TypeError,
        match=r"^path must be a planning\.ToolPath \(planning\.raster_path makes one\); "
        r"got types\.SimpleNamespace$",
    ):
        robot.validate(chair_cell, _raw(p))


def test_an_unknown_target_region_lists_the_known_ones(chair_cell, chair_path):
    with pytest.raises(
        robot.RobotError,
        match="unknown target region 'backrest' of workpiece 'chair'; known targets: seat, seat_area",
    ):
        robot.validate(chair_cell, chair_path, target="backrest")


def test_a_non_path_and_a_bad_feed_are_rejected(chair_cell, chair_path):
    with pytest.raises(
        TypeError, match=r"path must be a planning\.ToolPath .*; got builtins\.list"
    ):
        robot.validate(chair_cell, [1, 2, 3])
    with pytest.raises(robot.RobotError, match=r"feed_m_s must be > 0 m/s; got 0\.0"):
        robot.validate(chair_cell, chair_path, feed_m_s=0.0)


@pytest.mark.parametrize("value", [0, 1.5])
def test_scan_every_must_be_a_positive_integer(chair_cell, chair_path, value):
    with pytest.raises(robot.RobotError, match="scan_every must be an integer >= 1"):
        robot.validate(chair_cell, chair_path, scan_every=value)


def test_validation_is_deterministic(chair_cell, chair_path):
    piece = _sub(chair_path, slice(0, 12))
    a = robot.validate(chair_cell, piece).to_dict()
    b = robot.validate(chair_cell, piece).to_dict()
    for k in ("wall_time_s",):
        a.pop(k)
        b.pop(k)
    assert a == b


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"contact_threshold_n": 0.0}, r"contact_threshold_n must be > 0\.0; got 0\.0"),
        ({"sample_spacing_m": -0.01}, r"sample_spacing_m must be > 0\.0; got -0\.01"),
        ({"dwell_s": -1.0}, r"dwell_s must be >= 0 s; got -1\.0"),
        ({"control_hz": 0.0}, r"control_hz must be > 0; got 0\.0"),
    ],
)
def test_bad_execution_options_are_rejected(chair_cell, chair_path, kwargs, message):
    with pytest.raises(robot.RobotError, match=message):
        robot.validate(chair_cell, chair_path, **kwargs)


@pytest.mark.parametrize("shift_y", [0.0, 0.04])
def test_coverage_searched_near_the_path_equals_coverage_over_all_samples(
    chair_cell, chair_path, shift_y
):
    # Independent expectation: planning.coverage over every dense sample of the chair. Shifted
    # by 4 cm the footprint runs off the target, so the off-target area is exercised too.
    from robot.validation import executed_coverage

    s = chair_cell.dense_samples(0.005)
    tmask = np.asarray(s.masks["seat_area"], bool)
    pos = chair_path.positions + np.array([0.0, shift_y, 0.0])
    ic = np.asarray(chair_path.in_contact, bool)
    full = planning.coverage(
        pos,
        s.points,
        tmask,
        tool_radius=0.0625,
        area_per_point_m2=s.area_per_point_m2,
        normals=s.normals,
        in_contact=ic,
    )
    assert executed_coverage(s, tmask, pos, ic, pad_radius_m=0.0625) == (
        full.target_fraction,
        full.off_target_area_m2,
    )
    assert 0.5 < full.target_fraction and (shift_y == 0.0 or full.off_target_area_m2 > 0.0)
