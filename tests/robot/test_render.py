"""Offscreen rendering to PNG."""

from __future__ import annotations

import matplotlib.image
import numpy as np
import pytest
from toolpaths import line_path

import robot


def test_render_writes_a_non_blank_png_of_the_requested_size(chair_cell, tmp_path):
    chair_cell.reset()
    path = np.column_stack([np.linspace(-0.05, 0.25, 20), np.zeros(20), np.full(20, 0.21)])
    out = robot.render(
        chair_cell, tmp_path / "cell.png", path=line_path(path), width=320, height=240
    )
    img = matplotlib.image.imread(out)
    assert img.shape[:2] == (240, 320)
    assert img[..., :3].var() > 0


def test_path_markers_change_the_image(chair_cell):
    chair_cell.reset()
    plain = robot.render_array(chair_cell, width=160, height=120, camera="top")
    marked = robot.render_array(
        chair_cell,
        width=160,
        height=120,
        camera="top",
        path=line_path(np.array([[0.0, 0.0, 0.25], [0.1, 0.0, 0.25]])),
    )
    assert (plain != marked).any()


def test_unknown_camera_and_bad_sizes_are_rejected(chair_cell, tmp_path):
    with pytest.raises(robot.RobotError, match="unknown camera 'side'; known: overview, top"):
        robot.render(chair_cell, tmp_path / "x.png", camera="side")
    with pytest.raises(robot.RobotError, match="width and height must be positive integers"):
        robot.render(chair_cell, tmp_path / "x.png", width=0)
    with pytest.raises(robot.RobotError, match="exceeds the offscreen buffer"):
        robot.render(chair_cell, tmp_path / "x.png", width=5000, height=100)


def test_a_path_given_as_bare_positions_is_refused_naming_its_type(chair_cell, tmp_path):
    with pytest.raises(
        TypeError, match=r"^path must be a planning\.ToolPath .*; got numpy\.ndarray$"
    ):
        robot.render(chair_cell, tmp_path / "x.png", path=np.zeros((4, 3)))
