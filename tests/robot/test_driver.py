"""robot.MujocoDriver: hand-guiding onto the chair seat records contacts above 3 N, none in free
air; modes, wrench, real-time stepping, executing a validated path, bad input."""

from __future__ import annotations

import time

import numpy as np
import pytest

import planning
import robot
import workpieces
from workpieces.chair import seat_height

UP = np.array([0.0, 0.0, 1.0])


def _seat(x: float, y: float) -> np.ndarray:
    return np.array([x, y, float(seat_height(np.array([x]), np.array([y]))[0])])


@pytest.fixture()
def driver(chair_cell):
    chair_cell.reset()
    return robot.MujocoDriver(chair_cell)


def test_the_driver_satisfies_the_robot_driver_interface(driver):
    assert isinstance(driver, robot.RobotDriver)


def test_hold_keeps_the_pose_and_the_wrench_reads_zero_in_free_air(driver):
    p0 = driver.state().tcp_position
    driver.run_for(1.0)
    s = driver.state()
    assert np.linalg.norm(s.tcp_position - p0) < 0.002
    assert s.time_s == pytest.approx(1.0, abs=driver.dt)
    # the arm as a polyline: base (link0) ... tool frame, then the TCP
    assert s.link_positions.shape == (10, 3)
    np.testing.assert_allclose(s.link_positions[-1], s.tcp_position)
    np.testing.assert_allclose(s.link_positions[-2], s.flange_position)  # tool frame = sensor
    w = driver.wrench()
    # tool-load compensation: the tool's own weight (and its moment) is removed
    assert np.linalg.norm(w.force_n) < 0.2 and np.linalg.norm(w.torque_nm) < 0.02
    assert driver.contacts() == []


def test_guiding_down_onto_the_seat_records_contacts_above_3_n_on_the_seat_none_in_free_air(
    driver, chair_cell
):
    seen = []
    driver.on_contact(seen.append)
    driver.set_mode("hand_guiding")
    above = _seat(0.1, 0.0) + 0.05 * UP
    driver.guide(above, normal=UP)
    driver.run_for(2.5)
    s = driver.state()
    assert np.linalg.norm(s.tcp_position - above) < 0.005  # the arm followed the hand
    assert driver.contacts() == [] and seen == []  # in free air: nothing
    # the hand pulls 2 cm below the seat: the spring (400 N/m) presses about 8 N
    driver.guide(_seat(0.1, 0.0) - 0.02 * UP, normal=UP)
    driver.run_for(2.0)
    got = driver.contacts()
    assert len(got) > 20 and len(seen) == len(got)
    forces = np.array([c.force_n for c in got])
    assert (forces > 3.0).all()
    # settled: the sensor force equals the hand spring's pull, 400 N/m x the depth it is held at
    depth = _seat(0.1, 0.0)[2] - 0.02 - driver.state().tcp_position[2]
    assert forces[-1] == pytest.approx(-400.0 * depth, rel=0.1)
    # the compensated wrench is the contact's: MuJoCo's own contact force on the pad, and its
    # moment about the sensor point (r x F from the pressure centre)
    w = driver.wrench()
    solver = robot.scan_contacts(chair_cell)
    np.testing.assert_allclose(w.force_world_n, solver.pad_force_world, atol=0.05)
    r = solver.pad_center - driver.state().flange_position
    np.testing.assert_allclose(w.torque_world_nm, np.cross(r, solver.pad_force_world), atol=0.01)
    R = driver.state().flange_rotation
    np.testing.assert_allclose(w.force_n, R.T @ w.force_world_n, atol=1e-9)  # tool frame
    pts = driver.contact_points()
    # on the seat: near (0.1, 0) and within a few mm of the seat surface there
    assert np.abs(pts[:, :2] - [0.1, 0.0]).max() < 0.01
    heights = pts[:, 2] - seat_height(pts[:, 0], pts[:, 1])
    assert heights.min() > -0.005 and heights.max() < 0.01
    assert set(chair_cell.region_at(pts, tol_m=0.01)) <= {"seat", "seat_area"}
    # lifting off: no more contacts
    driver.guide(above, normal=UP)
    driver.run_for(1.5)
    n_after = len(driver.contacts())
    driver.run_for(1.0)
    assert len(driver.contacts()) == n_after
    driver.clear_contacts()
    assert driver.contacts() == [] and driver.contact_points().shape == (0, 3)


def test_a_handle_force_moves_the_floating_arm_and_gravity_compensation_alone_does_not(driver):
    driver.set_mode("gravity_compensation")
    p0 = driver.state().tcp_position
    driver.run_for(0.5)
    assert np.linalg.norm(driver.state().tcp_position - p0) < 0.002
    driver.set_mode("hand_guiding")
    driver.guide(force=[0.0, 0.0, 15.0])
    driver.run_for(0.3)
    assert driver.state().tcp_position[2] > p0[2] + 0.005


def test_advance_steps_whole_control_periods_of_wall_time_and_carries_the_rest(driver):
    n = driver.advance(0.1)
    assert n == int(0.1 / driver.dt)
    n2 = driver.advance(0.1)
    assert n + n2 == int(0.2 / driver.dt + 1e-9)
    assert driver.state().time_s == pytest.approx((n + n2) * driver.dt)
    assert driver.real_time_factor == pytest.approx(1.0, abs=driver.dt / 0.2 + 1e-9)
    # a long stall is not caught up at once: the simulation falls behind and says so
    driver.advance(5.0)
    assert driver.state().time_s < 0.2 + driver.max_lag_s + driver.dt
    assert driver.real_time_factor < 0.2


def test_the_background_thread_steps_in_real_time(driver):
    driver.start()
    with pytest.raises(robot.RobotError, match="already running"):
        driver.start()
    time.sleep(0.6)
    driver.stop()
    t = driver.state().time_s
    # Never ahead of the wall clock; how far behind depends on the machine's load (not a
    # speed test: the benchmark measures that), so only that it advanced at all.
    assert 0.0 < t <= 0.6 + 2 * driver.dt + 0.1
    assert 0.0 < driver.real_time_factor <= 1.01


@pytest.fixture(scope="module")
def short_path():
    s = workpieces.get("chair").sample_surface(0.01, seed=0)
    patch = s.points[s.masks["seat_area"] & (np.abs(s.points[:, 0]) < 0.06)]
    patch = patch[np.abs(patch[:, 1]) < 0.06]
    return planning.raster_path(patch, tool_radius=0.0625)


def test_execute_runs_a_validated_path_and_then_holds_its_end(driver, chair_cell, short_path):
    check = robot.validate(chair_cell, short_path, force_n=10.0)
    assert check.ok
    chair_cell.reset()
    t0 = driver.state().time_s
    report = driver.execute(short_path, validation=check, force_n=10.0)
    assert report.ok and report.force_mean_n == pytest.approx(10.0, abs=1.0)
    assert report.contact_fraction > 0.9
    s = driver.state()
    assert s.mode == "hold" and s.time_s == pytest.approx(t0 + report.sim_time_s)
    end = s.tcp_position
    driver.run_for(0.5)
    assert np.linalg.norm(driver.state().tcp_position - end) < 0.003
    assert np.linalg.norm(end - short_path.positions[-1]) < 0.02


def test_execute_refuses_a_path_whose_validation_failed(driver, short_path):
    failed = type("R", (), {"ok": False, "failure_reasons": ("the path collides.",)})()
    with pytest.raises(robot.RobotError, match=r"refusing to execute .*the path collides"):
        driver.execute(short_path, validation=failed)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda d: d.set_mode("teach"), "unknown driver mode 'teach'; accepted: gravity_"),
        (
            lambda d: d.guide([0, 0, 1]),
            "guide\\(\\) needs mode 'hand_guiding'; the driver is in 'hold'",
        ),
        (lambda d: d.advance(-1.0), "wall_dt must be a time >= 0 s; got -1.0"),
    ],
)
def test_bad_calls_say_what_is_wrong(driver, call, message):
    with pytest.raises(robot.RobotError, match=message):
        call(driver)


def test_bad_guide_arguments_say_what_is_wrong(driver):
    driver.set_mode("hand_guiding")
    with pytest.raises(robot.RobotError, match=r"guide target must be a finite \(3,\) vector"):
        driver.guide([0.0, 1.0])
    with pytest.raises(robot.RobotError, match="a target or a handle force, not both"):
        driver.guide([0, 0, 1], force=[0, 0, 1])
    with pytest.raises(robot.RobotError, match="press_force_n must be >= 0 N; got -2"):
        driver.guide([0, 0, 1], press_force_n=-2)
    with pytest.raises(robot.RobotError, match="guide normal must be non-zero"):
        driver.guide([0, 0, 1], normal=[0, 0, 0])
    with pytest.raises(robot.RobotError, match="control_hz must be > 0; got 0"):
        robot.MujocoDriver(driver.cell, control_hz=0)
