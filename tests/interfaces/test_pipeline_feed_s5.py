"""End to end on the test object's dome: the path plans a slower feed and validates at it."""

from __future__ import annotations

from dataclasses import replace

import pytest

import interfaces
import planning
import robot
import workpieces
from interfaces.task import TaskConfig
from robot.report import FEED_KEPT_FRACTION


@pytest.fixture(scope="module")
def dome_run() -> interfaces.PipelineResult:
    wp = workpieces.get("test_object")
    config = TaskConfig(
        seed=0, tau=workpieces.SENSORS["rgbd"].suggested_tau_m, tool=wp.default_tool
    )
    return interfaces.run_pipeline(
        workpiece="test_object", region="sphere_cap", sensor="rgbd", config=config, render=False
    )


def test_the_dome_path_plans_a_slower_feed_and_validates_at_it(dome_run):
    # Before the planned feed the dome's paths ran at 0.05 m/s and failed joint_speed on 19 of
    # 20 seeds (the arm held 0.021-0.039 m/s). Now the path plans ~omega R: the turn limit
    # (0.52 rad/s) x the dome's 6 cm radius; the in-contact mean is a little higher where a
    # segment's window reads less curvature (bench_turn_limit.py: 0.0313-0.0327 m/s, 10 sampled
    # seeds), and more so since session 6 (rim inset on the surface, exact wall keep-out): passes reach
    # the rim's blend into the slab, where the Poisson surface turns less (seed 0: 0.0348 m/s,
    # segment feeds 0.026-0.05, median 0.0345). Still well under the requested 0.05.
    s = dome_run.summary
    path = dome_run.task.path
    assert s.ok, s.validation["failure_reasons"]
    assert s.planned_feed_m_s is not None
    omega_r = robot.tool_turn_limit_rad_s() * 0.06
    assert 0.92 * omega_r < s.planned_feed_m_s < 1.15 * omega_r
    assert s.planned_feed_m_s < 0.8 * 0.05
    assert s.feed_note and "requested 0.05 m/s" in s.feed_note
    v = s.validation
    assert v["feed_achieved_m_s"] >= FEED_KEPT_FRACTION * v["feed_planned_m_s"]
    assert v["feed_planned_m_s"] == pytest.approx(path.planned_contact_feed_m_s, rel=1e-6)
    assert "planned feed" in s.line()


def test_the_same_dome_path_at_the_requested_feed_is_slowed_by_the_joints(dome_run):
    # the cause the planned feed answers: at the requested 0.05 m/s the joints cannot keep the
    # feed on the dome, so the validator slows many segments and the arm holds well under it.
    # (With the path IK's steadier choice (robot/ik.py steadiest_choice) seed 0's flat-feed run
    # may hold about 0.8 of 0.05 m/s, at the check's bound, while seeds 1 and 2 still fail
    # joint_speed at the flat feed; so this asserts the slowing, not the check's verdict.)
    path = dome_run.task.path
    cell = robot.build_cell(
        workpieces.get("test_object"), seed=0, tool="detail50", target="sphere_cap"
    )
    flat_out = replace(path, segment_feed_m_s=None, feed_note="")
    rep = robot.validate(cell, flat_out, target="sphere_cap")
    planned = dome_run.summary.validation
    assert rep.feed_achieved_m_s < 0.9 * 0.05
    # the planned feed is held better than the flat one, with fewer segments slowed (with
    # TURN_JOINT_FACTOR 2.0 and the surface rim inset: 67 slowed at the flat feed, 33 at the
    # planned; 3x held at factor 2.5)
    kept_planned = planned["feed_achieved_m_s"] / planned["feed_planned_m_s"]
    assert rep.feed_achieved_m_s / 0.05 < kept_planned - 0.1
    assert rep.slowed_segments > planned["slowed_segments"]
    assert planning.curvature_feed(flat_out, max_turn_rad_s=1e3).segment_feed_m_s is None


def test_the_tilting_stack_clears_the_neighbouring_block_on_the_dome():
    # With the walls' 2 mm clearance the stack check judged each grid cell at its centre only;
    # on the dome the stack tilts across a cell and the sander touched the block
    # (sander_geom-wp_1_block on sampled seeds 1 and 2 of bench_pipeline at e15c7e0). The
    # cell's corners are now checked too (planning/raster.py `_body_keep_out`).
    wp = workpieces.get("test_object")
    config = TaskConfig(
        seed=1, tau=workpieces.SENSORS["rgbd"].suggested_tau_m, tool=wp.default_tool
    )
    result = interfaces.run_pipeline(
        workpiece="test_object", region="sphere_cap", sensor="rgbd", config=config, render=False
    )
    s = result.summary
    assert "collision" not in s.failed_checks, s.validation["failure_reasons"]
