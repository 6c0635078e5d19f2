"""Demonstration sweeps run along the sides of the area where the pad fits (issue 7).

The test object's flat top is the block's top face, an axis-aligned 14 x 13 cm rectangle at
z = 0.10 m (workpieces/test_object); the area where the Ø50 mm pad fits on it is a nearly
square 8 x 7 cm. Framed on its principal axes, a stray 2 cm tongue of fitting samples (seed 4)
turned the sweeps 30 degrees: they ran 3.6, 11.2 and 0.8 cm, and a line won Algorithm 1.
"""

from __future__ import annotations

import numpy as np
import pytest

import robot
import workpieces
from interfaces import pipeline
from interfaces.task import TaskConfig, TaskModel

PAD = 0.025  # the detail pad's radius, the test object's default tool


def _angle_off_sides_deg(stroke: robot.Stroke) -> float:
    d = stroke.waypoints[-1] - stroke.waypoints[0]
    a = float(np.degrees(np.arctan2(d[1], d[0]))) % 90.0
    return min(a, 90.0 - a)


def _length(stroke: robot.Stroke) -> float:
    return float(np.linalg.norm(np.diff(stroke.waypoints, axis=0), axis=1).sum())


@pytest.mark.parametrize("seed", range(8))
def test_sweeps_on_the_flat_top_run_along_its_sides_and_are_alike(seed: int) -> None:
    wp = workpieces.get("test_object")
    strokes = pipeline.demonstration_strokes(wp, "flat_top", seed=seed, pad_radius_m=PAD)
    assert len(strokes) == 3
    # each sweep is parallel to a side of the rectangular face (the hand wobbles, the samples
    # the waypoints go through are 5 mm apart: within 12 degrees; before: up to 34)
    for s in strokes:
        assert _angle_off_sides_deg(s) < 12.0, (seed, _angle_off_sides_deg(s))
    # sweeps across a rectangle at offsets 10-90 % across are of a like length (before:
    # seed 4 had a sweep 7 % as long as the longest)
    lengths = [_length(s) for s in strokes]
    assert min(lengths) > 0.6 * max(lengths), lengths


def test_demonstrated_contacts_on_the_flat_top_select_the_plane_seed_4() -> None:
    # Before: a LineModel won with score 0.651 (136 of 216 contacts on the long diagonal
    # sweep). The flat top is a plane: Algorithm 1 must find it.
    wp = workpieces.get("test_object")
    config = TaskConfig(seed=4, tool="detail50", iterations_per_update=200)  # as the pipeline
    strokes = pipeline.demonstration_strokes(wp, "flat_top", seed=4, pad_radius_m=PAD)
    cell = robot.build_cell(wp, seed=4, tool="detail50", target="flat_top")
    demo = robot.record_demonstration(cell, strokes, seed=4)
    scan = wp.scan("rgbd", seed=4)
    seg = TaskModel(scan.points, config).add_contact_points(demo.points)
    assert seg is not None and seg.model == "plane", seg and seg.model
    truth = scan.mask("flat_top")
    iou = (seg.object_inliers & truth).sum() / (seg.object_inliers | truth).sum()
    assert iou > 0.9, iou
