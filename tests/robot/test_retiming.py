"""The reference's segment times: a floor per segment, and the re-run's slowing where the
executed joints passed their datasheet speed (robot.reference / robot.validation)."""

from __future__ import annotations

import numpy as np
import pytest

from robot.arm import IIWA14
from robot.reference import reference, segment_durations
from robot.validation import (
    RETIME_AFTER_S,
    RETIME_BEFORE_S,
    RETIME_MAX_STRETCH,
    retimed_durations,
)

LIMIT = np.asarray(IIWA14.joint_velocity_rad_s)


def _line_reference(k: int = 11, step_m: float = 0.005, feed: float = 0.05):
    p = np.column_stack([np.arange(k) * step_m, np.zeros(k), np.zeros(k)])
    n = np.tile([0.0, 0.0, 1.0], (k, 1))
    q = np.zeros((k, 7))
    q[:, 0] = np.linspace(0.0, 0.1, k)
    ic = np.ones(k, bool)
    return reference(p, n, ic, q, feed=feed, dwell_s=0.0, control_hz=62.5, dt_sim=0.006)


def test_min_durations_are_a_floor_per_segment() -> None:
    p = np.column_stack([np.arange(4) * 0.01, np.zeros(4), np.zeros(4)])
    lo = np.array([0.0, 1.0, 0.05])
    d = segment_durations(p, 0.05, min_durations=lo)
    # 10 mm at 50 mm/s is 0.2 s; the floor wins only on the middle segment
    np.testing.assert_allclose(d, [0.2, 1.0, 0.2])


def test_min_durations_of_the_wrong_length_are_refused() -> None:
    p = np.zeros((4, 3))
    p[:, 0] = np.arange(4) * 0.01
    with pytest.raises(ValueError, match=r"one time per segment, shape \(3,\); got \(2,\)"):
        segment_durations(p, 0.05, min_durations=np.ones(2))


def test_no_retiming_when_every_joint_stayed_within_its_datasheet_speed() -> None:
    ref = _line_reference()
    v = np.zeros((ref.n_tick, 7))
    v[:, 5] = 1.0 * LIMIT[5]  # at the limit, not past it
    assert retimed_durations(ref, v, 0.8) is None


def test_segments_around_an_over_speed_tick_are_stretched_by_its_ratio() -> None:
    # A1 ran at 1.2 x its limit on one tick; the reference aimed at 0.8: the segments whose
    # ticks lie from RETIME_BEFORE_S before to RETIME_AFTER_S after it take 1.2 / 0.8 = 1.5 x
    # as long, every other segment keeps its time.
    ref = _line_reference(k=41)
    v = np.zeros((ref.n_tick, 7))
    k = ref.n_tick // 2
    v[k, 0] = -1.2 * LIMIT[0]
    out = retimed_durations(ref, v, 0.8)
    assert out is not None
    lo = k - int(np.ceil(RETIME_BEFORE_S / ref.dt_c))
    hi = k + int(np.ceil(RETIME_AFTER_S / ref.dt_c))
    hit = np.unique(ref.seg[max(lo, 0) : hi + 1])
    expect = ref.durations.copy()
    expect[hit] *= 1.5
    np.testing.assert_allclose(out, expect)
    assert 1 < len(hit) < len(ref.durations)  # a window, neither one segment nor all


def test_a_far_overshoot_stretches_by_at_most_the_cap() -> None:
    # A joint at 29 x its limit (a dome path's A5 at retract) is no lag: the segments around
    # it take RETIME_MAX_STRETCH x as long, not 29 / 0.8 = 36 x.
    ref = _line_reference(k=41)
    v = np.zeros((ref.n_tick, 7))
    v[ref.n_tick // 2, 4] = 29.0 * LIMIT[4]
    out = retimed_durations(ref, v, 0.8)
    assert out is not None
    np.testing.assert_allclose((out / ref.durations).max(), RETIME_MAX_STRETCH)
