"""A long execution record thinned for a replay: the frames kept and the record made of them."""

from __future__ import annotations

import numpy as np
import pytest

import robot
from robot.report import even_frames


def _record(n: int, rate_hz: float = 20.0) -> robot.ExecutionRecord:
    t = np.arange(n, dtype=np.float32) / rate_hz
    return robot.ExecutionRecord(
        time_s=t,
        qpos=np.repeat(t[:, None], 7, axis=1),
        pad_position=np.repeat(t[:, None], 3, axis=1),
        pad_wxyz=np.repeat(t[:, None], 4, axis=1),
        rate_hz=rate_hz,
    )


def test_even_frames_keep_both_ends_evenly_spaced() -> None:
    np.testing.assert_array_equal(even_frames(11, 6), [0, 2, 4, 6, 8, 10])
    np.testing.assert_array_equal(even_frames(5, 5), np.arange(5))
    np.testing.assert_array_equal(even_frames(3, 100), np.arange(3))
    np.testing.assert_array_equal(even_frames(0, 4), [])
    np.testing.assert_array_equal(even_frames(9, 1), [0])
    with pytest.raises(robot.RobotError, match="max_frames must be >= 1; got 0"):
        even_frames(9, 0)


def test_a_decimated_record_holds_the_kept_frames_of_every_field() -> None:
    rec = _record(101)
    sub = rec.decimated(11)
    assert len(sub) == 11
    expected = np.arange(0, 101, 10) / np.float32(20.0)
    for field in (sub.time_s, sub.qpos[:, 3], sub.pad_position[:, 2], sub.pad_wxyz[:, 0]):
        np.testing.assert_allclose(field, expected, rtol=1e-6)
    assert sub.rate_hz == pytest.approx(2.0)  # every 10th frame of 20 Hz
    assert rec.decimated(500) is rec  # short enough: the record itself
