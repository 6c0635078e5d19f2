"""The planner's guard on grid sizes (point arrays are checked by `workpieces.as_points`)."""

from __future__ import annotations

import numpy as np

from planning.errors import PlanningError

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
