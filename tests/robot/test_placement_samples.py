"""The target samples the base placement works from: one definition for both sample sets."""

from __future__ import annotations

import numpy as np
import pytest

import workpieces
from robot.errors import RobotError
from robot.placement import pad_centre_samples, target_samples


@pytest.mark.parametrize("fn", [target_samples, pad_centre_samples])
def test_no_target_is_refused_with_the_workpiece_named(fn) -> None:
    wp = workpieces.get("test_object")
    with pytest.raises(
        RobotError, match=r"'test_object' has no surface samples in its targets \(\)"
    ):
        fn(wp, targets=(), **({"inset_m": 0.01} if fn is pad_centre_samples else {}))


def test_without_an_inset_the_pad_centres_are_the_target_samples() -> None:
    wp = workpieces.get("test_object")
    a, na = target_samples(wp, targets=("flat_top",), seed=3)
    b, nb = pad_centre_samples(wp, targets=("flat_top",), inset_m=0.0, seed=3)
    s = wp.sample_surface(0.02, seed=3)  # the same sample, independently masked
    np.testing.assert_array_equal(a, s.points[s.mask("flat_top")])
    np.testing.assert_array_equal(b, a)
    np.testing.assert_array_equal(nb, na)
