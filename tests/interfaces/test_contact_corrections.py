"""The simulated participant taps the target where the segmentation's inliers leave it out.

With 8 contacts, one placed just beyond the region (as a person does) is worth 1/8 in eq. 1:
a tilted plane, a sphere or a bent polynomial through all of them outscores the true surface
and leaves part of the target out (test object, rgbd, 20 seeds: flat_top 4-8 % on 5 seeds,
slope up to 20 %, freeform up to 16 %), which no crop or plan recovers.
"""

from __future__ import annotations

import numpy as np
import pytest

import workpieces
from interfaces.pipeline import missed_target_contact, simulated_corrections
from interfaces.task import TaskConfig, TaskError, TaskModel


def _grid(n: int = 60, step: float = 0.002) -> np.ndarray:
    u, v = np.meshgrid(np.arange(n) * step, np.arange(n) * step)
    return np.column_stack([u.ravel(), v.ravel(), np.zeros(u.size)])


def test_the_tap_goes_to_the_middle_of_the_largest_left_out_patch() -> None:
    pts = _grid()
    truth = np.ones(len(pts), dtype=bool)
    inliers = np.ones(len(pts), dtype=bool)
    # two left-out patches: a 2 cm square centred at (0.03, 0.03) and a 6 mm strip at the edge
    square = (np.abs(pts[:, 0] - 0.03) <= 0.01) & (np.abs(pts[:, 1] - 0.03) <= 0.01)
    strip = pts[:, 0] >= 0.112
    inliers[square | strip] = False
    tap = missed_target_contact(pts, truth, inliers)
    assert tap is not None
    assert np.hypot(tap[0] - 0.03, tap[1] - 0.03) <= 0.004


def test_no_tap_while_the_inliers_leave_out_at_most_the_allowed_share() -> None:
    pts = _grid()
    truth = np.ones(len(pts), dtype=bool)
    inliers = np.ones(len(pts), dtype=bool)
    inliers[: int(0.05 * len(pts))] = False  # exactly 5 %: the noise of a good model
    assert missed_target_contact(pts, truth, inliers) is None
    inliers[: int(0.05 * len(pts)) + 10] = False
    assert missed_target_contact(pts, truth, inliers) is not None
    # points that are not the target never draw a tap
    assert missed_target_contact(pts, np.zeros(len(pts), dtype=bool), inliers) is None


def test_bad_masks_and_settings_are_refused() -> None:
    pts = _grid(5)
    ok = np.ones(len(pts), dtype=bool)
    with pytest.raises(TaskError, match=r"bool masks of the 25 points; got shapes \(24,\)"):
        missed_target_contact(pts, ok[:-1], ok)
    with pytest.raises(TaskError, match=r"max_missed must be a share in \[0, 1\); got 1.5"):
        missed_target_contact(pts, ok, ok, max_missed=1.5)
    with pytest.raises(TaskError, match="radius_m must be a finite length > 0"):
        missed_target_contact(pts, ok, ok, radius_m=0.0)


@pytest.mark.parametrize(("region", "seed"), [("flat_top", 12), ("slope", 5)])
def test_the_corrected_segmentation_reaches_the_whole_target(region: str, seed: int) -> None:
    # flat_top seed 12: a plane tilted 6 degrees to catch the contact beyond the rim leaves out
    # 7 % of the top; slope seed 5: a sphere through all 8 contacts leaves out 20 %.
    wp = workpieces.get("test_object")
    scan = wp.scan("rgbd", seed=seed)
    task = TaskModel(
        scan.points, TaskConfig(seed=seed, iterations_per_update=200, tool=wp.default_tool)
    )
    task.add_contact_points(wp.sample_contacts(region, 8, seed=seed))
    samples = wp.sample_surface(0.005, seed=seed)
    target = samples.points[samples.mask(region)]

    def left_out() -> float:
        return float(np.mean(task.surface.distance(target) > 0.005))

    assert left_out() > 0.05  # the failure the corrections address (no fix needed otherwise)
    taps = simulated_corrections(task, scan.mask(region))
    assert 1 <= len(taps) <= 6
    assert np.all(np.asarray(wp.labels(taps, region, tol_m=0.01)) == "target")
    assert left_out() <= 0.01
