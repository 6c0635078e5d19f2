"""ToolPaths made by hand for the robot tests: poses along given positions, one pass."""

from __future__ import annotations

import numpy as np

import planning


def line_path(positions, normals=None, in_contact=None) -> planning.ToolPath:
    """A ToolPath through ``positions`` (K, 3): tool axis ``normals`` (default +z), feed
    direction +x, one pass, in contact unless ``in_contact`` (K,) says otherwise."""
    pos = np.asarray(positions, dtype=float)
    k = len(pos)
    return planning.ToolPath(
        positions=pos,
        normals=np.tile([0.0, 0.0, 1.0], (k, 1)) if normals is None else normals,
        tangents=np.tile([1.0, 0.0, 0.0], (k, 1)),
        pass_index=np.zeros(k, np.int64),
        in_contact=np.ones(k, bool) if in_contact is None else in_contact,
        move=np.full(k, planning.MOVE_KINDS.index("pass"), np.int8),
        direction=np.array([1.0, 0.0, 0.0]),
    )
