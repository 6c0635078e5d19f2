"""TaskModel: keep-out points of regions to spare keep the 6 mm margin, walls the wall clearance."""

from __future__ import annotations

import numpy as np
import pytest

from interfaces.task import KEEP_OUT_MARGIN_M, WALL_CLEARANCE_M, TaskConfig, TaskError, TaskModel

R = 0.025  # the detail pad


def _scene(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A 0.3 x 0.2 m patch at z = 0 with, beside it, the 3 cm high top of a wall (y >= 0.1)
    and a 2 cm protector (y <= -0.1, x >= 0); the protector's points are the excluded ones."""
    rng = np.random.default_rng(seed)
    g = np.mgrid[-0.15:0.15:0.004, -0.1:0.1:0.004].reshape(2, -1).T
    patch = np.column_stack([g, np.zeros(len(g))])
    g = np.mgrid[-0.15:0.15:0.004, 0.1:0.15:0.004].reshape(2, -1).T
    wall = np.column_stack([g, np.full(len(g), 0.03)])
    g = np.mgrid[0.0:0.15:0.004, -0.15:-0.1:0.004].reshape(2, -1).T
    protector = np.column_stack([g, np.full(len(g), 0.02)])
    pts = np.vstack([patch, wall, protector])
    pts = pts + rng.normal(0.0, 0.0005, pts.shape)
    excluded = np.zeros(len(pts), dtype=bool)
    excluded[len(patch) + len(wall) :] = True
    return pts, excluded


CONTACTS = np.array([[-0.1, -0.05, 0.0], [0.1, -0.05, 0.0], [0.0, 0.05, 0.0], [0.1, 0.05, 0.0]])
CONFIG = TaskConfig(iterations_per_update=30, seed=1, tool="detail50", tau=0.003)


@pytest.fixture(scope="module")
def tasks() -> tuple[TaskModel, TaskModel]:
    pts, excluded = _scene()
    known = TaskModel(pts, CONFIG, excluded=excluded)
    unknown = TaskModel(pts, CONFIG)
    for t in (known, unknown):
        t.add_contact_points(CONTACTS)
    return known, unknown


def test_walls_and_excluded_keep_out_points_are_told_apart(tasks) -> None:
    known, unknown = tasks
    assert len(known.walls) > 0 and len(known.keep_out) > 0
    assert np.all(known.walls[:, 1] > 0.09)  # the wall's top, not the protector
    assert np.all(known.keep_out[:, 1] < -0.05)  # the protector and the rim facing it
    # not known which points are to spare: every keep-out point keeps the excluded margin
    assert len(unknown.walls) == 0
    np.testing.assert_array_equal(unknown.keep_out, unknown.obstacles)


def test_the_pad_keeps_the_excluded_margin_from_the_protector_and_less_from_the_wall(tasks):
    known, unknown = tasks
    for t in (known, unknown):
        pc = t.path.positions[t.path.in_contact]
        beside = pc[:, 0] > 0.02  # along the protector (x >= 0)
        # the protector's edge (y = -0.1, frayed by the noise) stays r + 6 mm away either way
        assert pc[beside, 1].min() >= -0.1 + R + KEEP_OUT_MARGIN_M
    near_known = 0.1 - known.path.positions[known.path.in_contact][:, 1].max()
    near_unknown = 0.1 - unknown.path.positions[unknown.path.in_contact][:, 1].max()
    assert near_unknown >= R + KEEP_OUT_MARGIN_M
    assert R + WALL_CLEARANCE_M - 0.001 <= near_known <= R + WALL_CLEARANCE_M + 0.004


def test_a_bad_excluded_mask_is_refused() -> None:
    pts, excluded = _scene()
    with pytest.raises(TaskError, match="bool mask"):
        TaskModel(pts, CONFIG, excluded=excluded[:-1])
    with pytest.raises(TaskError, match="bool mask"):
        TaskModel(pts, CONFIG, excluded=excluded.astype(int))
