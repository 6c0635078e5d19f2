"""The executed coverage's two losses at pass ends (session 6, issue 7): the measure dropped the
ends of each contact run between its kept ticks, and the reference lifted the tool while the
trailing pad was still short of the pass end."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from robot.errors import RobotError
from robot.reference import reference
from robot.validation import _coverage, contact_ticks, validate
from workpieces import SurfaceSample

R = 0.010  # pad radius of the closed-form cases, m


def _line_samples(x0: float, x1: float, step: float) -> SurfaceSample:
    """Samples on the x axis of the plane z = 0 (normals +z), all in the target."""
    x = np.arange(x0, x1 + 1e-12, step)
    pts = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    n = np.tile([0.0, 0.0, 1.0], (len(x), 1))
    inside = np.ones(len(x), bool)
    return SurfaceSample(
        points=pts,
        normals=n,
        region=np.full(len(x), "t", dtype=object),
        area_per_point_m2=1e-6,
        masks={"t": inside},
        kinds={"t": "target"},
    )


def test_contact_ticks_keep_each_runs_first_and_last_tick() -> None:
    flags = np.zeros(40, bool)
    flags[3:17] = True
    flags[25:38] = True
    got = contact_ticks(flags, 10)
    np.testing.assert_array_equal(got, [0, 3, 10, 16, 20, 25, 30, 37])


def test_executed_coverage_counts_a_run_that_starts_and_ends_between_kept_ticks() -> None:
    # The pad runs in contact from tick 3 (x = 3 mm) to tick 96 (x = 96 mm), 1 mm per tick.
    # Its footprint (radius 10 mm) covers the axis from -7 mm to 106 mm: closed form. With only
    # every 10th tick kept, the measured run was ticks 10..90 (covering 0..100 mm).
    n = 100
    pad = np.column_stack([np.arange(n) * 1e-3, np.zeros(n), np.zeros(n)])
    executed = np.zeros(n, bool)
    executed[3:97] = True
    samples = _line_samples(-0.03025, 0.130, 0.0005)  # none on the footprint's edge
    dt_c = 0.018
    feed = 0.0002 / dt_c  # 0.2 mm per tick at this feed: the measure keeps every 10th tick
    cell = SimpleNamespace(
        dense_samples=lambda spacing: samples, tool=SimpleNamespace(pad_radius_m=R)
    )
    log = SimpleNamespace(pad_position=pad)
    ref = SimpleNamespace(dt_c=dt_c, n_tick=n)
    frac, off = _coverage(cell, log, ref, executed, "t", feed, 0.005)  # type: ignore[arg-type]
    x = samples.points[:, 0]
    expected = np.mean((x >= 0.003 - R) & (x <= 0.096 + R))
    assert frac == pytest.approx(expected, abs=1e-12)
    assert off == 0.0


def _pass_and_lift(end_hold_s: float):
    # touch down at x = 0, a 20 mm pass in contact, then a lift 50 mm up
    p = np.array([[0.0, 0, 0], [0.01, 0, 0], [0.02, 0, 0], [0.02, 0, 0.05]])
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    ic = np.array([True, True, True, False])
    q = np.zeros((4, 7))
    return reference(
        p, n, ic, q, feed=0.05, dwell_s=0.3, control_hz=62.5, dt_sim=0.006, end_hold_s=end_hold_s
    )


def test_the_reference_holds_the_lift_off_pose_in_force_mode() -> None:
    plain, held = _pass_and_lift(0.0), _pass_and_lift(0.2)
    # arrivals: 0.3 s dwell + 2 x 0.2 s of pass, then the lift (0.05 m at 0.05 m/s = 1 s)
    dt = held.dt_c
    at_end = (held.tt >= 0.7 + dt) & (held.tt < 0.9 - dt)  # holding the pass end
    assert at_end.any()
    np.testing.assert_allclose(held.position[at_end], [[0.02, 0.0, 0.0]] * int(at_end.sum()))
    assert held.force_mode[at_end].all() and held.dwell[at_end].all()
    assert (held.ramp[at_end] == 1.0).all()  # full force: only a touch-down ramps
    # without the hold the tool is already lifting in position mode at those times
    late = (plain.tt >= 0.7 + dt) & (plain.tt < 0.9 - dt)
    assert not plain.force_mode[late].any()
    assert plain.position[late][:, 2].min() > 0.0
    # the run lasts the hold longer; the moving times are the same
    assert held.tt[-1] - plain.tt[-1] == pytest.approx(0.2, abs=dt)
    np.testing.assert_allclose(held.durations, plain.durations)


def test_validate_refuses_a_negative_end_hold(box_cell) -> None:
    from planning import ToolPath

    p = np.array([[0.0, 0, 0.1], [0.01, 0, 0.1]])
    path = ToolPath(
        positions=p,
        normals=np.tile([0.0, 0, 1], (2, 1)),
        tangents=np.tile([1.0, 0, 0], (2, 1)),
        pass_index=np.zeros(2, int),
        in_contact=np.ones(2, bool),
        move=np.ones(2, int),
        direction=np.array([1.0, 0, 0]),
    )
    with pytest.raises(RobotError, match=r"end_hold_s must be >= 0 s; got -0.1"):
        validate(box_cell, path, end_hold_s=-0.1)
