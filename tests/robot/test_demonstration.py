"""Kinesthetic demonstration: contacts recorded only above the force threshold."""

from __future__ import annotations

import math

import numpy as np
import pytest

import robot
import workpieces
from workpieces.chair import seat_height


def _on_seat(x, y):
    x, y = np.atleast_1d(np.asarray(x, float)), np.atleast_1d(np.asarray(y, float))
    return np.column_stack([x, y, seat_height(x, y)])


def _press(cell, threshold, ramp_s=2.0, peak=10.0):
    # a slow, gentle touch-down (1 cm at 1 cm/s) so the landing itself stays under 3 N
    stroke = robot.Stroke(
        _on_seat(0.1, 0.0),
        speed_m_s=0.01,
        press_force_n=peak,
        ramp_s=ramp_s,
        hover_m=0.01,
        gap_m=0.0,
    )
    demo = robot.record_demonstration(
        cell, [stroke], force_threshold_n=threshold, noise_m=0.0, force_noise=0.0, seed=0
    )
    return stroke, demo


def test_a_press_ramp_is_recorded_from_where_the_sensor_crosses_3_n(chair_cell):
    stroke, demo = _press(chair_cell, 3.0)
    above = demo.sample_forces > 3.0
    assert above.any() and not above.all()
    first = int(np.argmax(above))
    assert demo.times[0] == demo.sample_times[first]
    # recorded exactly the samples above the threshold, nothing below it
    assert len(demo) == int(above.sum())
    np.testing.assert_array_equal(demo.times, demo.sample_times[above])
    assert (demo.forces > 3.0).all()
    # the solver's own contact force agrees with the sensor where recording starts
    assert demo.solver_forces[0] == pytest.approx(demo.forces[0], abs=0.5)
    # and the hand's press (0 -> 10 N over 2 s, after coming down 10 mm at 10 mm/s) is 3 N
    # there: while pressing, the hand pushes with its press only, no spring along the normal
    dt = 1.0 / demo.sample_hz  # one sample per control period
    t0 = math.ceil((stroke.hover_m - stroke.gap_m) / stroke.speed_m_s / dt) * dt
    press_at_first = stroke.press_force_n * (demo.times[0] - t0) / stroke.ramp_s
    assert press_at_first == pytest.approx(3.0, abs=0.25)
    # the recorded point is the pad centre on the seat where the hand pressed
    np.testing.assert_allclose(demo.points[0][:2], [0.1, 0.0], atol=0.005)


def test_a_higher_threshold_records_later_and_only_above_it(chair_cell):
    _, low = _press(chair_cell, 3.0)
    _, high = _press(chair_cell, 6.0)
    assert high.times[0] > low.times[0]
    assert (high.forces > 6.0).all()
    assert len(high) == int((high.sample_forces > 6.0).sum())


def _strokes():
    xs = np.linspace(0.0, 0.2, 5)
    return [
        robot.Stroke(_on_seat(xs, np.full(5, y)), speed_m_s=0.1, press_force_n=10.0, ramp_s=0.2)
        for y in (-0.06, 0.06)
    ]


def test_same_seed_same_demonstration_other_seed_other_one(chair_cell):
    a = robot.record_demonstration(chair_cell, _strokes(), seed=3)
    b = robot.record_demonstration(chair_cell, _strokes(), seed=3)
    c = robot.record_demonstration(chair_cell, _strokes(), seed=4)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.forces, b.forces)
    assert len(a) != len(c) or not np.allclose(a.points, c.points)


def test_strokes_over_the_seat_area_give_contacts_on_the_seat_area(chair_cell):
    demo = robot.record_demonstration(chair_cell, _strokes(), seed=1)
    assert len(demo) > 50
    assert set(np.unique(demo.stroke_index)) == {0, 1}
    labels = workpieces.get("chair").labels(demo.points, "seat_area", tol_m=0.008)
    assert (labels == "target").mean() > 0.95
    assert np.median(np.abs(demo.forces - demo.solver_forces)) < 0.5


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"force_threshold_n": 0.0}, "force_threshold_n must be > 0; got 0.0"),
        ({"sample_hz": -1.0}, "sample_hz must be > 0; got -1.0"),
        ({"noise_m": -0.1}, "noise_m and force_noise must be >= 0"),
    ],
)
def test_bad_recording_options_are_rejected(chair_cell, kwargs, message):
    with pytest.raises(robot.RobotError, match=message):
        robot.record_demonstration(chair_cell, _strokes(), **kwargs)


def test_no_strokes_or_wrong_objects_are_rejected(chair_cell):
    with pytest.raises(robot.RobotError, match="strokes must contain at least one Stroke"):
        robot.record_demonstration(chair_cell, [])
    with pytest.raises(robot.RobotError, match=r"strokes\[0\] must be a robot.Stroke; got ndarray"):
        robot.record_demonstration(chair_cell, [np.zeros((3, 3))])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"waypoints": np.zeros((0, 3))},
            r"^stroke waypoints must contain at least 1 point; got 0$",
        ),
        (
            {"waypoints": np.array([[0.0, np.nan, 0.2]])},
            r"^stroke waypoints must be finite; got 1 non-finite value \(first at row 0\)$",
        ),
        ({"speed_m_s": 0.0}, "speed_m_s must be > 0.0"),
        ({"press_force_n": -1.0}, "press_force_n must be >= 0"),
        ({"normals": np.zeros((1, 3))}, r"normals must be non-zero vectors of shape \(1, 3\)"),
        (
            {"normals": np.full((1, 3), np.nan)},
            r"^stroke normals must be finite; got 3 non-finite values \(first at row 0\)$",
        ),
    ],
)
def test_bad_strokes_are_rejected(kwargs, message):
    args = {"waypoints": np.array([[0.1, 0.0, 0.2]])} | kwargs
    with pytest.raises(robot.RobotError, match=message):
        robot.Stroke(**args)


DOME_CENTER, DOME_R = np.array([0.07, -0.065, 0.02]), 0.06  # workpieces.test_object's dome


def _on_dome(polar_deg: np.ndarray, azimuth_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Points of the test object's sphere cap and their outward normals."""
    t, a = np.radians(polar_deg), math.radians(azimuth_deg)
    n = np.column_stack([np.sin(t) * math.cos(a), np.sin(t) * math.sin(a), np.cos(t)])
    return DOME_CENTER + DOME_R * n, n


@pytest.fixture(scope="module")
def dome_cell() -> robot.WorkCell:
    return robot.build_cell(
        workpieces.get("test_object"), seed=0, tool="detail50", target="sphere_cap"
    )


def test_contacts_on_a_dome_are_the_touching_points_not_the_tilted_pads_centre(dome_cell):
    # The hand holds the Ø50 mm pad 40 degrees off the dome's normal (the press turns it part
    # of the way back): a flat pad on a sphere then touches off its centre, and the centre
    # rides above the surface (measured: 7-10 mm; the points: within 0.01 mm).
    w, n = _on_dome(np.linspace(-20.0, 20.0, 6), 0.0)
    tilt = math.radians(40.0)
    held = n * math.cos(tilt) + np.array([0.0, math.sin(tilt), 0.0])
    stroke = robot.Stroke(w, normals=held, speed_m_s=0.03)
    demo = robot.record_demonstration(dome_cell, [stroke], noise_m=0.0, seed=0)
    assert len(demo) > 20
    off_points = np.linalg.norm(demo.points - DOME_CENTER, axis=1) - DOME_R
    off_centres = np.linalg.norm(demo.pad_centers - DOME_CENTER, axis=1) - DOME_R
    # the dome is a 2 mm mesh: its chords lie up to ~0.01 mm inside the sphere
    assert np.abs(off_points).max() < 0.002, np.abs(off_points).max()
    assert np.median(off_centres) > 0.004, np.median(off_centres)
    # each point is under its pad's centre (along the tool axis, within the pad)
    assert np.linalg.norm(demo.points - demo.pad_centers, axis=1).max() < 0.025


def _along(points: np.ndarray, w: np.ndarray) -> np.ndarray:
    d = w[-1] - w[0]
    return (points - w[0]) @ (d / np.linalg.norm(d))


def test_the_pad_follows_a_stroke_over_the_dome_to_its_end(dome_cell):
    # A stroke over the top of the dome, 35 degrees either side (7.3 cm of arc), the hand left
    # to itself (no scripted normals). Before the hand pressed along the surface it feels, the
    # pad stuck on the first flank (it pressed along the waypoint's normal, 38 degrees off the
    # flank's, so the pull went into the slope): contacts covered 29 % of the stroke and ended
    # 49 mm short. Now the hand presses along the felt normal, leads the lagging pad and
    # finishes the stroke before lifting (measured: 95 %, 4.7 mm).
    w, _ = _on_dome(np.linspace(-35.0, 35.0, 8), 90.0)
    demo = robot.record_demonstration(
        dome_cell, [robot.Stroke(w)], noise_m=0.0, force_noise=0.0, seed=0
    )
    s = _along(demo.points, w)
    chord = float(np.linalg.norm(w[-1] - w[0]))
    assert (s.max() - s.min()) / chord > 0.9, (s.min(), s.max(), chord)
    assert np.linalg.norm(demo.points[-1] - w[-1]) < 0.01
    # the recorded points are on the dome
    off = np.linalg.norm(demo.points - DOME_CENTER, axis=1) - DOME_R
    assert np.abs(off).max() < 0.002


def test_the_hand_slows_where_the_surface_turns_and_keeps_its_speed_on_the_flat(
    dome_cell, chair_cell
):
    # On the dome (R = 6 cm) the normal turns 1/R rad per metre: at 5 cm/s that is 0.83 rad/s,
    # above the 0.3 rad/s the hand allows, so it moves at 0.3 R = 1.8 cm/s there.
    w, _ = _on_dome(np.linspace(-30.0, 30.0, 13), 90.0)
    arc = DOME_R * math.radians(60.0)
    demo = robot.record_demonstration(dome_cell, [robot.Stroke(w)], noise_m=0.0, seed=0)
    pressed = demo.times.max() - demo.times.min()
    slow = arc / (0.3 * DOME_R)
    assert pressed > 0.9 * slow, (pressed, slow)
    fast = robot.record_demonstration(
        dome_cell, [robot.Stroke(w, max_turn_rad_s=None)], noise_m=0.0, seed=0
    )
    assert fast.times.max() - fast.times.min() < 0.6 * pressed
    # a gently curved stroke (the chair seat, 20 cm at 5 cm/s) keeps the speed asked for: the
    # same run as without the limit
    xs = np.linspace(0.0, 0.2, 5)
    seat = [
        robot.record_demonstration(
            chair_cell,
            [robot.Stroke(_on_seat(xs, np.zeros(5)), max_turn_rad_s=turn)],
            noise_m=0.0,
            seed=0,
        )
        for turn in (0.3, None)
    ]
    np.testing.assert_array_equal(seat[0].sample_times, seat[1].sample_times)


def test_a_stroke_rejects_a_bad_turn_rate():
    with pytest.raises(robot.RobotError, match=r"max_turn_rad_s must be > 0 or None; got 0.0"):
        robot.Stroke(np.array([[0.1, 0.0, 0.2]]), max_turn_rad_s=0.0)
