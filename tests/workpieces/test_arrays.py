"""The one point-array check: shapes, row counts, non-finite values, the caller's error class."""

from __future__ import annotations

import numpy as np
import pytest

import workpieces
from workpieces import PointArrayError, WorkpieceError, as_points


def test_a_good_array_comes_back_as_float64_and_is_not_copied():
    pts = np.arange(12, dtype=float).reshape(4, 3)
    out = as_points(pts)
    assert out is pts
    ints = as_points([[1, 2, 3], [4, 5, 6]])
    assert ints.dtype == np.float64 and ints.shape == (2, 3)
    np.testing.assert_array_equal(ints, [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])


def test_a_strided_view_comes_back_c_contiguous_with_the_same_values():
    base = np.arange(30, dtype=float).reshape(10, 3)
    view = base[::2]
    out = as_points(view)
    assert out.flags.c_contiguous
    np.testing.assert_array_equal(out, base[[0, 2, 4, 6, 8]])


@pytest.mark.parametrize(
    ("value", "shape"),
    [(np.zeros((120, 2)), "(120, 2)"), (np.zeros(3), "(3,)"), (np.zeros((2, 3, 1)), "(2, 3, 1)")],
)
def test_a_wrong_shape_is_named_with_the_shape_received(value, shape):
    with pytest.raises(PointArrayError) as info:
        as_points(value)
    assert str(info.value) == f"points must have shape (N, 3); got {shape}"


def test_the_dimension_and_name_are_the_callers():
    assert as_points(np.zeros((5, 2)), "outline", dim=2).shape == (5, 2)
    with pytest.raises(PointArrayError) as info:
        as_points(np.zeros((5, 3)), "outline", dim=2)
    assert str(info.value) == "outline must have shape (N, 2); got (5, 3)"


def test_too_few_rows_are_refused_with_the_count():
    with pytest.raises(PointArrayError) as info:
        as_points(np.zeros((2, 3)), "polygon", min_rows=3)
    assert str(info.value) == "polygon must contain at least 3 points; got 2"
    with pytest.raises(PointArrayError) as info:
        as_points(np.zeros((0, 3)), min_rows=1)
    assert str(info.value) == "points must contain at least 1 point; got 0"
    assert as_points(np.zeros((0, 3))).shape == (0, 3)


def test_non_finite_values_are_counted_and_the_first_row_named():
    pts = np.zeros((40, 3))
    pts[17, 0] = np.nan
    pts[17, 2] = np.inf
    pts[30, 1] = -np.inf
    pts[39, :] = np.nan
    expected = int((~np.isfinite(pts)).sum())  # 6 values in rows 17, 30, 39
    with pytest.raises(PointArrayError) as info:
        as_points(pts)
    assert (
        str(info.value)
        == f"points must be finite; got {expected} non-finite values (first at row 17)"
    )
    with pytest.raises(
        PointArrayError, match=r"^points must be finite; got 1 non-finite value \(first"
    ):
        as_points([[0.0, 0.0, 0.0], [0.0, np.nan, 0.0]])


def test_non_finite_values_pass_when_not_checked():
    pts = np.array([[np.nan, 0.0, 0.0]])
    assert np.isnan(as_points(pts, finite=False)[0, 0])


def test_a_single_point_is_one_row_only_when_asked():
    assert as_points([1.0, 2.0, 3.0], single=True).shape == (1, 3)
    with pytest.raises(PointArrayError, match=r"got \(3,\)"):
        as_points([1.0, 2.0, 3.0])


@pytest.mark.parametrize("value", [[["a", "b", "c"]], [[1.0, 2.0], [3.0]], {"x": 1}])
def test_what_is_not_numbers_is_refused_without_a_numpy_traceback(value):
    with pytest.raises(PointArrayError, match=r"^points must (be an array of numbers|have shape)"):
        as_points(value)


def test_the_callers_error_class_is_raised_and_the_default_is_a_value_error():
    assert issubclass(PointArrayError, ValueError)
    with pytest.raises(WorkpieceError, match=r"must have shape \(N, 3\)"):
        as_points(np.zeros((4, 2)), error=WorkpieceError)


def test_the_workpieces_queries_use_the_check():
    # the public queries of a workpiece raise the package's error with the shared wording
    with pytest.raises(WorkpieceError, match=r"^polygon must contain at least 3 points; got 2$"):
        workpieces.polygon_labels(np.zeros((5, 3)), np.zeros((2, 3)))
