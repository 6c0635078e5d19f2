"""own_surface: the scan's points over the surface are its own, a ridge beyond its rim is not."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from planning import PlanningError
from planning.obstacles import own_surface
from segmentation import SurfaceMesh
from tests.grid_meshes import grid_arrays

SIZE = 0.1  # the plate z = 0 over [0, SIZE]^2
WITHIN, BESIDE = 0.015, 0.005  # 3 tau and tau of an rgbd scan (tau 5 mm)


def _plate(rotation: Rotation | None = None, shift: np.ndarray | None = None) -> SurfaceMesh:
    V, T = grid_arrays(10, SIZE)
    if rotation is not None:
        V = rotation.apply(V) + shift
    return SurfaceMesh.from_arrays(V, T)


def _scene() -> tuple[np.ndarray, np.ndarray]:
    """Points over the plate (z within +-14 mm, some above 15 mm) and a ridge row beyond its rim
    x = SIZE, 11 mm up, 1.5-9.5 mm out; with their closed-form answer: over the plate the offset
    to the closest point is (0, 0, z), beyond the rim (d, 0, h) from the rim's edge."""
    rng = np.random.default_rng(3)
    over = np.c_[rng.uniform(0.005, SIZE - 0.005, (300, 2)), rng.uniform(-0.02, 0.02, 300)]
    expect_over = np.abs(over[:, 2]) <= WITHIN
    d = np.linspace(0.0015, 0.0095, 9)
    ridge = np.c_[SIZE + d, np.full(9, 0.05), np.full(9, 0.011)]
    expect_ridge = (np.hypot(d, 0.011) <= WITHIN) & (d <= BESIDE)
    return np.vstack([over, ridge]), np.r_[expect_over, expect_ridge]


def test_points_over_the_plate_within_the_band_are_its_own_and_a_ridge_beyond_the_rim_is_not():
    pts, expect = _scene()
    got = own_surface(pts, _plate(), within_m=WITHIN, beside_m=BESIDE)
    np.testing.assert_array_equal(got, expect)
    # the ridge 5.5-9.5 mm beyond the rim lies within 3 tau of the mesh: distance alone (the rule
    # before) called it the region's own surface, and the tool stack was not checked against it
    ridge = pts[-9:]
    assert np.all(_plate().distance(ridge) <= WITHIN)
    assert not got[-9:][ridge[:, 0] > SIZE + BESIDE].any()


def test_the_answer_does_not_change_under_a_rigid_motion():
    pts, expect = _scene()
    rot = Rotation.from_euler("xyz", [25.0, -40.0, 70.0], degrees=True)
    shift = np.array([0.3, -0.2, 0.5])
    got = own_surface(rot.apply(pts) + shift, _plate(rot, shift), within_m=WITHIN, beside_m=BESIDE)
    np.testing.assert_array_equal(got, expect)


def test_no_points_give_an_empty_mask():
    assert own_surface(np.empty((0, 3)), _plate(), within_m=WITHIN, beside_m=BESIDE).shape == (0,)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"within_m": -0.001, "beside_m": BESIDE},
            "within_m must be a finite length >= 0 m; got -0.001",
        ),
        (
            {"within_m": WITHIN, "beside_m": float("nan")},
            "beside_m must be a finite length >= 0 m; got nan",
        ),
    ],
)
def test_a_bad_length_is_refused(kwargs, message):
    with pytest.raises(PlanningError, match=message):
        own_surface(np.zeros((1, 3)), _plate(), **kwargs)


def test_bad_points_or_a_surface_without_project_are_refused():
    with pytest.raises(PlanningError, match=r"\(N, 3\)"):
        own_surface(np.zeros((4, 2)), _plate(), within_m=WITHIN, beside_m=BESIDE)
    with pytest.raises(PlanningError, match="surface must have project"):
        own_surface(np.zeros((1, 3)), object(), within_m=WITHIN, beside_m=BESIDE)
