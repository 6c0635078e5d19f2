"""On a curved region the tool stack's keep-out is checked on a grid: the pad centres must come
as close to the neighbour as the stack's clearance allows, not a coarse cell short of it (the
test object's dome: pad centres 21 deg from the top toward the block where the stack clears
up to 25 deg, benchmarks/bench_sphere_cap_reach.py; session 7)."""

from __future__ import annotations

import numpy as np
from sphere_model import DETAIL_STACK, SphereModel, stack_clearance

from planning.clearance import STACK_AXIS_LAG_M, STACK_MAX_TILT_RAD
from planning.raster import raster_path
from planning.walls import WALL_CLEARANCE_M

STACK = DETAIL_STACK


def test_on_the_dome_the_pad_comes_to_within_a_fine_cell_of_the_stack_clearance() -> None:
    """The dome (R 6 cm, 4 cm high) 1.3 cm from a block 2 cm taller, whose points the stack
    clears by the walls' clearance (`body_clear_of_walls`): the closest pose's stack keeps that
    clearance (safety) and no more than 1.5 mm beyond it. On the pad-radius / 8 grid (3.1 mm
    cells, centres checked with half a cell diagonal more and corners with half a cell) it
    kept 4.4 mm beyond it."""
    R, c = 0.06, np.array([0.07, 0.0, -0.02])
    rng = np.random.default_rng(0)
    d = rng.normal(size=(30000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    cap = c + R * d[d[:, 2] > 1 / 3]
    block = np.mgrid[-0.03:0.0:0.002, -0.06:0.06:0.002, 0.0:0.06:0.002].reshape(3, -1).T
    block = block[(block[:, 0] > -0.002) | (block[:, 2] > 0.058)]  # its face and top
    path = raster_path(
        cap,
        tool_radius=0.025,
        model=SphereModel(c, R),
        tool_body=STACK,
        body_clear_of_walls=block,
        wall_clearance_m=WALL_CLEARANCE_M,
    )
    p = path.positions[path.in_contact]
    assert len(p) > 20
    gap = stack_clearance(p, c, min(STACK_MAX_TILT_RAD, STACK_AXIS_LAG_M / R), block)
    assert WALL_CLEARANCE_M <= gap <= WALL_CLEARANCE_M + 0.0015
