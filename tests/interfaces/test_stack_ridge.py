"""TaskModel: the tool stack clears a neighbour's low ridge just beyond the region's rim.

The test object's ramp ends in a ridge 12 mm above the freeform region's rim, 9-13 mm from
the region's mesh: not proud enough for an obstacle, and within the 3 tau that counted as the
region's own surface, so the stack was checked against neither and the sander touched the
ramp (freeform sampled seed 16, session 7). Here the same in closed form: a flat patch and a
ridge row 8.3 mm high, 4.5 mm beyond its rim.
"""

from __future__ import annotations

import numpy as np
import pytest

from interfaces.task import TaskConfig, TaskModel

R = 0.025  # the detail pad, and its sander body's radius
RIDGE_Y, RIDGE_H = 0.1045, 0.0083  # the patch ends at y = 0.1
CONFIG = TaskConfig(iterations_per_update=30, seed=1, tool="detail50", tau=0.003)
CONTACTS = np.array([[-0.1, -0.05, 0.0], [0.1, -0.05, 0.0], [0.0, 0.05, 0.0], [0.1, 0.05, 0.0]])


@pytest.fixture(scope="module")
def scene() -> tuple[TaskModel, np.ndarray]:
    rng = np.random.default_rng(0)
    g = np.mgrid[-0.15:0.15:0.004, -0.1:0.1:0.004].reshape(2, -1).T
    patch = np.column_stack([g, np.zeros(len(g))])
    x = np.arange(-0.15, 0.15, 0.002)
    ridge = np.column_stack([x, np.full(len(x), RIDGE_Y), np.full(len(x), RIDGE_H)])
    pts = np.vstack([patch, ridge]) + rng.normal(0.0, 0.0002, (len(patch) + len(ridge), 3))
    task = TaskModel(pts, CONFIG)
    task.add_contact_points(CONTACTS)
    return task, pts[len(patch) :]


def test_the_ridge_is_no_obstacle_and_lies_within_3_tau_of_the_mesh(scene) -> None:
    task, ridge = scene
    # why a distance rule alone missed it: lower than an obstacle (3 tau = 9 mm), nearer the
    # mesh than the 1 cm the region's own surface was allowed
    assert not np.any(task.obstacles[:, 1] > 0.1)
    assert np.median(task.cleaned.mesh.distance(ridge)) < 0.01


def test_the_sander_body_keeps_the_margin_from_a_low_ridge_beside_the_rim(scene) -> None:
    task, ridge = scene
    pc = task.path.positions[task.path.in_contact]
    # on the flat patch the tool axis is +z and the ridge stands within the body's height
    # (8-88 mm above the pad face): its distance from the body is its distance from the axis
    # in the plane minus the body's radius (before the fix: 1.6 mm)
    gap = np.linalg.norm(pc[:, None, :2] - ridge[None, :, :2], axis=2).min() - R
    assert gap >= task.keep_out_margin_m - 0.0005
