"""The one seed helper: ints, Generators passed through, clear errors for what is not a seed."""

from __future__ import annotations

import numpy as np
import pytest

import workpieces
from workpieces import SeedError, WorkpieceError, as_rng


def test_the_same_seed_gives_the_same_numbers_as_numpy():
    a = as_rng(7).standard_normal(5)
    b = as_rng(7).standard_normal(5)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, np.random.default_rng(7).standard_normal(5))
    assert not np.array_equal(a, as_rng(8).standard_normal(5))


def test_numpy_integers_are_seeds():
    np.testing.assert_array_equal(as_rng(np.int64(3)).random(3), np.random.default_rng(3).random(3))


def test_a_generator_is_passed_through_and_its_stream_goes_on():
    gen = np.random.default_rng(1)
    assert as_rng(gen) is gen
    first = as_rng(gen).random()
    second = as_rng(gen).random()
    ref = np.random.default_rng(1)
    assert (first, second) == (ref.random(), ref.random())


@pytest.mark.parametrize(
    ("seed", "shown"),
    [
        (True, "True (bool)"),
        (np.True_, "np.True_ (bool)"),
        (2.5, "2.5 (float)"),
        ("1", "'1' (str)"),
    ],
)
def test_bools_floats_and_strings_are_refused_naming_what_was_given(seed, shown):
    with pytest.raises(SeedError) as info:
        as_rng(seed)
    assert str(info.value) == f"seed must be an int >= 0 or a numpy Generator; got {shown}"


def test_a_negative_seed_is_refused():
    with pytest.raises(SeedError) as info:
        as_rng(-1, name="participant seed")
    assert str(info.value) == "participant seed must be an int >= 0 or a numpy Generator; got -1"


def test_none_is_fresh_entropy_only_when_allowed():
    with pytest.raises(SeedError, match=r"got None \(NoneType\)"):
        as_rng(None)
    assert isinstance(as_rng(None, allow_none=True), np.random.Generator)
    with pytest.raises(
        SeedError, match=r"must be an int >= 0, a numpy Generator or None; got 1\.0"
    ):
        as_rng(1.0, allow_none=True)


def test_the_callers_error_class_is_raised_and_the_default_is_a_value_error():
    assert issubclass(SeedError, ValueError)
    with pytest.raises(WorkpieceError, match="seed must be"):
        as_rng(-3, error=WorkpieceError)


def test_a_workpiece_scan_with_the_same_seed_gives_the_same_points():
    wp = workpieces.get("box")
    a = wp.sample_surface(0.02, seed=4).points
    b = wp.sample_surface(0.02, seed=4).points
    c = wp.sample_surface(0.02, seed=np.random.default_rng(4)).points
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)
    with pytest.raises(WorkpieceError, match="seed must be an int >= 0"):
        wp.sample_surface(0.02, seed=-1)
