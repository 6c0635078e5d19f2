"""The tool stack above the pad keeps clear of what stands proud next to a tilted region."""

from __future__ import annotations

import numpy as np
import pytest
from sphere_model import SphereModel

from planning import PlanningError
from planning.clearance import body_blocked
from planning.raster import raster_path

STACK = ((0.025, 0.008, 0.088), (0.04, 0.088, 0.123))  # the detail pad's body and F/T sensor


def _fixed(p: np.ndarray, n: np.ndarray):
    def lift(uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.tile(p, (len(uv), 1)), np.tile(n, (len(uv), 1))

    return lift


def test_a_point_blocks_exactly_when_inside_a_cylinder_plus_margin() -> None:
    a = np.radians(40.0)
    n = np.array([-np.sin(a), 0.0, np.cos(a)])  # tilted toward -x
    side = np.array([np.cos(a), 0.0, np.sin(a)])  # perpendicular to the axis, in the x-z plane
    lift = _fixed(np.zeros(3), n)
    uv = np.zeros((1, 2))
    # 50 mm up the axis (inside the body's span), 28 mm off it: body radius 25 + margin 6
    assert body_blocked(uv, lift, (0.05 * n + 0.028 * side)[None], STACK, 0.006)[0]
    assert not body_blocked(uv, lift, (0.05 * n + 0.032 * side)[None], STACK, 0.006)[0]
    # 100 mm up: the sensor's 40 mm radius
    assert body_blocked(uv, lift, (0.1 * n + 0.045 * side)[None], STACK, 0.006)[0]
    # below the body (the pad's own height is the planner's in-plane keep-out)
    assert not body_blocked(uv, lift, (0.004 * n)[None], STACK, 0.006)[0]


def _dome_next_to_a_block():
    """The test object's dome (R 6 cm, 4 cm high) with a block 1.3 cm from its rim, 2 cm
    taller than the dome: the block's edge lies beyond the pad's in-plane keep-out."""
    R, c = 0.06, np.array([0.07, 0.0, -0.02])
    rng = np.random.default_rng(0)
    d = rng.normal(size=(30000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    cap = c + R * d[d[:, 2] > 1 / 3]
    block = np.mgrid[-0.03:0.0:0.003, -0.06:0.06:0.004, 0.0:0.06:0.004].reshape(3, -1).T
    block = block[(block[:, 0] > -0.003) | (block[:, 2] > 0.056)]  # its wall and top
    return cap, SphereModel(c, R), block


def test_raster_keeps_the_tilted_stack_off_a_neighbouring_block() -> None:
    cap, model, block = _dome_next_to_a_block()
    plain = raster_path(cap, tool_radius=0.025, model=model, keep_out=block)
    kept = raster_path(cap, tool_radius=0.025, model=model, keep_out=block, tool_body=STACK)

    def hits(path) -> int:
        n_hit = 0
        for p, n in zip(
            path.positions[path.in_contact], path.normals[path.in_contact], strict=True
        ):
            d = block - p
            h = d @ n
            rho = np.linalg.norm(d - h[:, None] * n, axis=1)
            n_hit += any(((h >= lo) & (h <= hi) & (rho <= r + 0.006)).any() for r, lo, hi in STACK)
        return n_hit

    assert hits(plain) > 0  # the pad's keep-out alone leaves the body leaning on the block
    assert hits(kept) == 0  # checked independently of planning.clearance
    assert kept.in_contact.sum() > 0.3 * plain.in_contact.sum()


def test_bad_cylinders_are_refused() -> None:
    cap, model, block = _dome_next_to_a_block()
    with pytest.raises(PlanningError, match=r"tool_body cylinders must be \(radius > 0"):
        raster_path(
            cap, tool_radius=0.025, model=model, keep_out=block, tool_body=((0.02, 0.05, 0.01),)
        )
