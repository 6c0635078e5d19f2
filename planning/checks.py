"""Input checks shared by the planning functions: one wording for a wrong shape or a NaN row."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planning.errors import PlanningError


def finite_rows(arr: NDArray[np.float64], what: str, *, row: str = "row") -> None:
    """Raise naming the first row (or pose) of ``arr`` that holds a NaN or inf."""
    bad = ~np.all(np.isfinite(arr.reshape(len(arr), -1)), axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise PlanningError(f"{what} must be finite; {row} {i} is {arr[i].tolist()}")


def point_rows(
    value: ArrayLike, what: str, *, shape: str = "(N, 3)", dim: int = 3
) -> NDArray[np.float64]:
    """``value`` as a float (n, dim) array with finite rows, or a PlanningError naming ``what``."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise PlanningError(f"{what} must have shape {shape}; got {arr.shape}")
    finite_rows(arr, what)
    return arr


#: Largest occupancy grid the planner builds (cells); its distance transform holds 8 bytes a
#: cell, so this bounds it to about 160 MB.
MAX_GRID_CELLS = 20_000_000


def check_grid(shape: tuple[int, ...], cell_m: float, what: str) -> None:
    """Refuse a grid that would not fit in memory, naming the extent that asked for it (a
    cloud in millimetres read as metres, or a few stray points far away)."""
    cells = float(np.prod(np.asarray(shape, dtype=float)))
    if cells > MAX_GRID_CELLS:
        extent = " x ".join(f"{n * cell_m:.4g}" for n in shape)
        raise PlanningError(
            f"{what} span {extent} m; at the planner's grid pitch of {cell_m:.3g} m that is "
            f"{cells:.3g} cells (at most {MAX_GRID_CELLS:.3g}): is the cloud in metres, and the "
            f"region a table-top workpiece (a few metres at most)? Check the units or crop the "
            f"stray points"
        )
