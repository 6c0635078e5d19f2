"""TaskModel and TaskConfig own and check their input: the caller's array, tau, the tool's force."""

from __future__ import annotations

import numpy as np
import pytest

from interfaces.task import TaskConfig, TaskError, TaskModel


def _patch(seed: int = 0) -> np.ndarray:
    """A 0.4 x 0.3 m horizontal patch at z = 0.1 m, 0.5 mm noise."""
    rng = np.random.default_rng(seed)
    pts = np.column_stack(
        [rng.uniform(-0.2, 0.2, 2000), rng.uniform(-0.15, 0.15, 2000), np.full(2000, 0.1)]
    )
    return pts + rng.normal(0, 0.0005, pts.shape)


def _grid() -> np.ndarray:
    """A noise-free grid exactly 0.4 x 0.3 m (largest side 0.4 m)."""
    u, v = np.meshgrid(np.linspace(-0.2, 0.2, 41), np.linspace(-0.15, 0.15, 31))
    return np.column_stack([u.ravel(), v.ravel(), np.full(u.size, 0.1)])


CONTACTS = np.array([[-0.1, -0.1, 0.1], [0.1, -0.05, 0.1], [0.0, 0.1, 0.1], [0.15, 0.1, 0.1]])


def test_editing_the_callers_array_afterwards_changes_nothing() -> None:
    points = _patch()
    pristine = points.copy()
    cfg = TaskConfig(iterations_per_update=20, seed=3)
    task = TaskModel(points, cfg)
    points[:] = 5.0  # the caller reuses its buffer
    np.testing.assert_array_equal(task.object_points, pristine)
    seg = task.add_contact_points(CONTACTS)
    reference = TaskModel(pristine, cfg).add_contact_points(CONTACTS)
    assert seg is not None and reference is not None
    assert seg.model == reference.model == "plane"
    np.testing.assert_array_equal(seg.object_inliers, reference.object_inliers)


def test_the_object_points_held_are_read_only() -> None:
    task = TaskModel(_patch())
    with pytest.raises(ValueError, match="read-only"):
        task.object_points[0, 0] = 1.0


def test_a_list_of_points_is_accepted_and_copied() -> None:
    rows = _patch().tolist()
    task = TaskModel(rows)
    rows[0][0] = 99.0
    assert task.object_points[0, 0] != 99.0 and task.object_points.shape == (2000, 3)


def test_tau_of_a_tenth_of_the_cloud_or_more_is_refused() -> None:
    with pytest.raises(TaskError, match=r"tau 0.05 m is too large for a cloud 40 cm across"):
        TaskModel(_grid(), TaskConfig(tau=0.05))
    assert TaskModel(_grid(), TaskConfig(tau=0.039)).config.tau == 0.039  # just below a tenth


def test_too_few_object_points_are_refused_before_the_tau_check() -> None:
    with pytest.raises(ValueError, match=r"object points must contain at least 3 points; got 2"):
        TaskModel(np.zeros((2, 3)))


@pytest.mark.parametrize(
    ("tool", "force", "limit"), [("orbital125", 61.0, "60 N"), ("detail50", 26.0, "25 N")]
)
def test_a_force_above_the_tools_maximum_is_refused(tool: str, force: float, limit: str) -> None:
    with pytest.raises(
        TaskError, match=rf"force_n must be > 0 newtons and at most {limit}, the most the"
    ):
        TaskConfig(tool=tool, force_n=force)


def test_the_tools_maximum_force_itself_is_accepted() -> None:
    assert TaskConfig(tool="detail50", force_n=25.0).force_n == 25.0
