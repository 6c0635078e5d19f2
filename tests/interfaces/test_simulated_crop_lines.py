"""The simulated crop of a target drawn on a larger smooth surface ends at the drawn line.

The chair's `seat_area` is a rectangle on the smooth seat (x in [-0.05, 0.25], y in [-0.13,
0.13]); beyond its edges the seat goes on. A user sees the marked area and crops at its line.
The allowance for surface "right over the target" (4 mm beside it, at or below its tangent
plane) is meant for a rim where the target's own surface ends (the HMD box top rounding
down); kept beyond a drawn line it left a strip of seat the sander then worked (off-target
area median 56 cm² over 20 seeds, 31.5 cm² before the allowance).
"""

from __future__ import annotations

import numpy as np
import pytest

import workpieces
from interfaces.pipeline import simulated_crop
from interfaces.task import TaskConfig, TaskModel
from workpieces.chair import SEAT_AREA_XY


def _outside_mm(xy: np.ndarray) -> np.ndarray:
    """How far (mm) each (x, y) lies outside the seat_area rectangle (0 inside)."""
    x0, y0, x1, y1 = SEAT_AREA_XY
    dx = np.maximum(np.maximum(x0 - xy[:, 0], xy[:, 0] - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - xy[:, 1], xy[:, 1] - y1), 0.0)
    return np.hypot(dx, dy) * 1000.0


@pytest.fixture(scope="module")
def chair_task() -> TaskModel:
    wp = workpieces.get("chair")
    seed = 0
    scan = wp.scan("rgbd", seed=seed)
    t = TaskModel(
        scan.points, TaskConfig(seed=seed, iterations_per_update=200, tool=wp.default_tool)
    )
    t.add_contact_points(wp.sample_contacts("seat_area", 8, seed=seed))
    return t


def test_the_crop_of_the_seat_area_keeps_nothing_beyond_its_drawn_line(
    chair_task: TaskModel,
) -> None:
    wp = workpieces.get("chair")
    edit = simulated_crop(chair_task, wp, "seat_area")
    assert edit is not None
    vertices = np.asarray(chair_task.surface.vertices)
    kept = np.ones(len(vertices), dtype=bool)
    kept[np.asarray(edit.vertices)] = False
    out = _outside_mm(vertices[kept, :2])
    # The seat is nearly level: a vertex's nearest seat point lies within a fraction of a
    # millimetre of it in plan. The rule with the allowance kept vertices up to 4 mm out.
    assert out.max() <= 1.0, f"a kept vertex lies {out.max():.1f} mm beyond the drawn line"
    # ... and the crop still keeps the area itself: every vertex well inside stays.
    inside = _outside_mm(vertices[:, :2]) == 0.0
    x0, _, x1, y1 = SEAT_AREA_XY
    deep = (
        inside
        & (vertices[:, 0] > x0 + 0.01)
        & (vertices[:, 0] < x1 - 0.01)
        & (np.abs(vertices[:, 1]) < y1 - 0.01)
    )
    assert kept[deep].all()
