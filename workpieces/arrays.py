"""The one check of a point array at a package boundary, with one wording for each fault.

Every package converts an array-like of points once, with `as_points`, and raises its own
error class (``error=SegmentationError``, ``error=PlanningError``, ...) so its callers keep
catching what they caught; the messages are the same everywhere:

    points must be an array of numbers; got could not convert string to float: 'x'
    points must have shape (N, 3); got (120, 2)
    points must contain at least 3 points; got 2
    points must be finite; got 4 non-finite values (first at row 17)
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["PointArrayError", "as_points"]


class PointArrayError(ValueError):
    """A point array of the wrong type, shape or size, or with NaN/inf (the default error of
    `as_points` when the caller names no package error)."""


def as_points(
    value: object,
    name: str = "points",
    *,
    dim: int = 3,
    min_rows: int = 0,
    finite: bool = True,
    single: bool = False,
    error: type[Exception] = PointArrayError,
) -> NDArray[np.float64]:
    """``value`` as a C-contiguous float64 ``(N, dim)`` array, or ``error(message)``.

    ``name`` is what the message calls the array ("mesh vertices", "boundary[2]");
    ``min_rows`` is the fewest rows accepted; ``finite`` refuses NaN/inf; ``single`` accepts
    one point of shape ``(dim,)`` as a ``(1, dim)`` array. The caller's array is returned
    itself (not copied) when it already is C-contiguous float64 of the right shape.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise error(f"{name} must be an array of numbers; got {exc}") from None
    if single and arr.shape == (dim,):
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise error(f"{name} must have shape (N, {dim}); got {arr.shape}")
    if len(arr) < min_rows:
        noun = "point" if min_rows == 1 else "points"
        raise error(f"{name} must contain at least {min_rows} {noun}; got {len(arr)}")
    if finite:
        bad = ~np.isfinite(arr)
        if bad.any():
            count = int(bad.sum())
            row = int(np.flatnonzero(bad.any(axis=1))[0])
            values = "value" if count == 1 else "values"
            raise error(
                f"{name} must be finite; got {count} non-finite {values} (first at row {row})"
            )
    return np.ascontiguousarray(arr)
