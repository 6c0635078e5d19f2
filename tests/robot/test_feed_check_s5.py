"""The validator holds a run to the path's planned feed (slower on tight curvature)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import robot
from robot.arm import IIWA14
from robot.errors import RobotError
from robot.reference import segment_durations
from robot.report import FEED_KEPT_FRACTION


def _report(**changes: Any) -> robot.ValidationReport:
    """A report that passes every check (the dome run's figures), with ``changes``."""
    fields: dict[str, Any] = dict(
        workpiece="test_object",
        target="sphere_cap",
        tool="detail50",
        n_poses=60,
        reachable=True,
        unreachable_indices=(),
        unreachable_positions=(),
        ik_position_error_max_m=0.0,
        tracking_error_mean_m=0.001,
        tracking_error_max_m=0.002,
        force_commanded_n=10.0,
        force_mean_n=10.0,
        force_min_n=9.0,
        force_max_n=11.0,
        force_mean_contact_solver_n=10.0,
        contact_fraction=0.9,
        excluded_contact=False,
        collision=False,
        collisions=(),
        n_collision_steps=0,
        joint_speed_max_fraction=0.8,
        joint_speed_worst_joint=5,
        coverage=0.6,
        off_target_area_m2=0.0,
        feed_m_s=0.05,
        path_length_m=0.35,
        sim_time_s=12.0,
        wall_time_s=2.0,
        joint_speed_limit_fraction=0.8,
        feed_achieved_m_s=0.028,
    )
    return robot.ValidationReport(**{**fields, **changes})


def test_the_feed_check_compares_with_the_planned_feed():
    # 0.028 m/s achieved: 56 % of the commanded 0.05 m/s, 90 % of the planned 0.031 m/s
    assert not _report().ok  # planned unknown: held to the commanded feed
    planned = _report(feed_planned_m_s=0.031, feed_note="feed 0.031 m/s ...")
    assert planned.ok and planned.planned_feed == pytest.approx(0.031)
    assert planned.to_dict()["planned_feed"] == pytest.approx(0.031)
    # ... but a run that cannot hold the planned feed still fails, and says so
    slow = _report(feed_planned_m_s=0.031, feed_achieved_m_s=FEED_KEPT_FRACTION * 0.031 - 1e-4)
    assert slow.failed_checks == ("joint_speed",)
    (reason,) = slow.failure_reasons
    assert "of the planned 0.031 m/s (commanded 0.05 m/s)" in reason
    assert slow.feed_reduced
    fast = _report(feed_planned_m_s=0.025, joint_speed_max_fraction=1.63, joint_speed_worst_joint=6)
    (reason,) = fast.failure_reasons
    assert "A6 moved 1.63 x" in reason
    assert "at the planned feed 0.025 m/s (commanded 0.05 m/s)" in reason


def test_the_tool_turn_limit_comes_from_the_slowest_joint():
    slowest = min(IIWA14.joint_velocity_rad_s)
    assert slowest == pytest.approx(math.radians(75.0))  # A4's datasheet speed
    assert robot.tool_turn_limit_rad_s() == pytest.approx(0.8 * slowest / 2.0)
    assert robot.tool_turn_limit_rad_s(0.5) == pytest.approx(0.5 * slowest / 2.0)
    for bad in (0.0, 1.5, float("nan")):
        with pytest.raises(RobotError, match=r"fraction must be in \(0, 1\]"):
            robot.tool_turn_limit_rad_s(bad)


def test_segment_times_follow_each_segments_planned_feed():
    p = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.03, 0.0, 0.0]])
    np.testing.assert_allclose(segment_durations(p, np.array([0.05, 0.02])), [0.2, 1.0])
    np.testing.assert_allclose(segment_durations(p, 0.05), [0.2, 0.4])
