"""The demonstration sweeps' frame is the minimum-area rectangle of `planning`, long side first.

Expectations come from the construction: points of a known rectangle turned by a known angle.
"""

from __future__ import annotations

import numpy as np
import pytest

from interfaces import pipeline


def _rectangle_points(
    long_m: float, short_m: float, angle_deg: float, seed: int, extra: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Corners and seeded interior samples of a ``long_m`` x ``short_m`` rectangle centred on
    the origin whose long side is turned ``angle_deg`` from +x; also its (long, short) unit axes
    as rows. ``extra``: more points in the rectangle's own frame."""
    rng = np.random.default_rng(seed)
    half = np.array([long_m, short_m]) / 2
    local = np.vstack(
        [[[-1, -1], [1, -1], [1, 1], [-1, 1]] * half, rng.uniform(-half, half, size=(200, 2))]
    )
    if extra is not None:
        local = np.vstack([local, extra])
    a = np.radians(angle_deg)
    axes = np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
    return local @ axes, axes


@pytest.mark.parametrize(("angle", "seed"), [(0.0, 0), (35.0, 1), (-50.0, 2), (80.0, 3)])
def test_frame_runs_along_the_long_side(angle: float, seed: int) -> None:
    uv, axes = _rectangle_points(0.08, 0.03, angle, seed)
    out = pipeline._rectangle_frame(uv)
    # the long side is the first axis, signed so that its x component is not negative
    u = axes[0] if axes[0, 0] >= 0 else -axes[0]
    expected = uv @ np.array([u, [-u[1], u[0]]]).T
    np.testing.assert_allclose(out, expected, atol=1e-9)
    np.testing.assert_allclose(np.ptp(out, axis=0), [0.08, 0.03], atol=1e-9)


def test_near_square_sides_the_one_nearest_the_principal_axis_comes_first() -> None:
    # 8 x 7.9 cm (within 2 %), long side at 60 degrees; a dense row of samples along the short
    # side (inside the rectangle, so the rectangle is the same) turns the principal axis to it
    row = np.c_[np.zeros(400), np.linspace(-0.0395, 0.0395, 400)]
    uv, axes = _rectangle_points(0.08, 0.079, 60.0, 4, extra=row)
    _, _, vt = np.linalg.svd(uv - uv.mean(axis=0), full_matrices=False)
    uv = (uv - uv.mean(axis=0)) @ vt.T  # the pipeline's principal frame
    short_dir = axes[1] @ vt.T
    assert abs(short_dir[0]) > 0.99  # the short side now lies along the first principal axis
    out = pipeline._rectangle_frame(uv)
    np.testing.assert_allclose(np.ptp(out, axis=0), [0.079, 0.08], atol=1e-9)


def test_collinear_points_keep_their_frame() -> None:
    uv = np.c_[np.linspace(-0.05, 0.05, 20), np.zeros(20)]
    np.testing.assert_array_equal(pipeline._rectangle_frame(uv), uv)
