"""The planned feed on curved surfaces (planning.feed) and its ToolPath fields."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import planning
from planning import PlanningError, ToolPath
from planning.toolpath import LIFT, PASS


def _arc_path(radius: float, degrees: float, n: int, feed: float = 0.05) -> ToolPath:
    """A pass over the top of a sphere of ``radius`` (polar -deg/2..deg/2 in the x-z plane),
    normals radial, then one lift pose 2 cm above the last."""
    a = np.radians(np.linspace(-0.5 * degrees, 0.5 * degrees, n))
    nrm = np.c_[np.sin(a), np.zeros(n), np.cos(a)]
    pos = radius * nrm
    pos = np.vstack([pos, pos[-1] + 0.02 * nrm[-1]])
    nrm = np.vstack([nrm, nrm[-1]])
    tan = np.c_[np.cos(a), np.zeros(n), -np.sin(a)]
    tan = np.vstack([tan, tan[-1]])
    return ToolPath(
        positions=pos,
        normals=nrm,
        tangents=tan,
        pass_index=np.r_[np.zeros(n, dtype=int), -1],
        in_contact=np.r_[np.ones(n, dtype=bool), False],
        move=np.r_[np.full(n, PASS), LIFT],
        direction=np.array([1.0, 0.0, 0.0]),
        feed_m_s=feed,
        tool_radius_m=0.025,
    )


def test_curvature_of_a_sphere_arc_is_one_over_its_radius():
    for radius in (0.06, 0.2):
        p = _arc_path(radius, 80.0, 81)
        k = planning.segment_curvatures(p.positions, p.normals, p.in_contact, 0.025)
        on = p.in_contact[:-1] & p.in_contact[1:]
        # the polyline's chord is shorter than the arc by < 0.01 %: kappa within 0.5 % of 1/R
        np.testing.assert_allclose(k[on], 1.0 / radius, rtol=5e-3)
        assert (k[~on] == 0.0).all()


def test_feed_on_a_6cm_dome_is_the_turn_limit_times_the_radius():
    p = planning.curvature_feed(_arc_path(0.06, 70.0, 71), max_turn_rad_s=0.5)
    feeds = p.planned_feeds
    on = p.in_contact[:-1] & p.in_contact[1:]
    np.testing.assert_allclose(feeds[on], 0.5 * 0.06, rtol=5e-3)  # v = omega R = 0.03 m/s
    assert feeds[~on] == pytest.approx(0.05)  # the lift keeps the requested feed
    assert p.planned_contact_feed_m_s == pytest.approx(0.03, rel=5e-3)
    assert "requested 0.05 m/s" in p.feed_note and "6.0 cm" in p.feed_note
    # the duration is at the planned feeds: the arc (7.33 cm) at 0.03, the lift at 0.05
    arc = 0.06 * math.radians(70.0)
    assert p.duration_s == pytest.approx(arc / 0.03 + 0.02 / 0.05, rel=1e-3)


def test_flat_or_gently_curved_paths_keep_the_requested_feed():
    flat = _arc_path(1e4, math.degrees(0.1 / 1e4), 21)  # 10 cm on a 10 km sphere: flat
    for path in (flat, _arc_path(0.5, 10.0, 21)):  # R 0.5 m at 0.05 m/s turns 0.1 rad/s
        out = planning.curvature_feed(path, max_turn_rad_s=0.5)
        assert out.segment_feed_m_s is None and out.feed_note == ""
        assert out.duration_s == pytest.approx(path.length_m / 0.05)


def test_scan_noise_on_a_flat_region_does_not_read_as_curvature():
    # normals jittering by 3 degrees from pose to pose (5 mm apart): over one 5 mm segment
    # that reads as up to 1.9 rad/s at 0.05 m/s, over the 25 mm window (the pad radius) as
    # at most 0.44 rad/s, below the 0.5 rad/s limit
    rng = np.random.default_rng(0)
    p = _arc_path(1e4, math.degrees(0.2 / 1e4), 41)  # flat, 20 cm, poses 5 mm apart
    n = p.normals.copy()
    n[:-1, :2] += rng.normal(0.0, math.radians(3.0), (len(n) - 1, 2))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    noisy = replace(p, normals=n)
    out = planning.curvature_feed(noisy, max_turn_rad_s=0.5)
    assert out.segment_feed_m_s is None


def test_bad_feed_inputs_are_refused():
    p = _arc_path(0.06, 40.0, 21)
    with pytest.raises(PlanningError, match="max_turn_rad_s must be > 0"):
        planning.curvature_feed(p, max_turn_rad_s=0.0)
    with pytest.raises(PlanningError, match="window_m must be > 0"):
        planning.segment_curvatures(p.positions, p.normals, p.in_contact, -1.0)
    k = len(p) - 1
    with pytest.raises(PlanningError, match=rf"one feed per segment, shape \({k},\)"):
        replace(p, segment_feed_m_s=np.full(k + 1, 0.03))
    with pytest.raises(PlanningError, match=r"segment 2 has 0\.06"):
        replace(p, segment_feed_m_s=np.r_[0.03, 0.03, 0.06, np.full(k - 3, 0.03)])
    with pytest.raises(PlanningError, match="segment 0 has 0"):
        replace(p, segment_feed_m_s=np.r_[0.0, np.full(k - 1, 0.03)])


def test_planned_feeds_survive_the_dict_round_trip():
    p = planning.curvature_feed(_arc_path(0.06, 70.0, 71), max_turn_rad_s=0.5)
    q = ToolPath.from_dict(p.to_dict())
    np.testing.assert_array_equal(q.segment_feed_m_s, p.segment_feed_m_s)
    assert q.feed_note == p.feed_note
    assert p.to_dict()["planned_contact_feed_m_s"] == pytest.approx(0.03, rel=5e-3)
