"""own_surface: the scan's points over the surface are its own, and beyond its rim all but what
rises above it (a neighbour's ridge is not; the floor or the surface running on past a crop is)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from planning import PlanningError
from planning.obstacles import own_surface
from segmentation import SurfaceMesh
from tests.grid_meshes import grid_arrays

SIZE = 0.1  # the plate z = 0 over [0, SIZE]^2
WITHIN, BESIDE, RISE = 0.015, 0.005, 0.005  # 3 tau, tau and tau of an rgbd scan (tau 5 mm)
UP = np.array([0.0, 0.0, 1.0])


def _plate(rotation: Rotation | None = None, shift: np.ndarray | None = None) -> SurfaceMesh:
    V, T = grid_arrays(10, SIZE)
    if rotation is not None:
        V = rotation.apply(V) + shift
    return SurfaceMesh.from_arrays(V, T)


def _scene() -> tuple[np.ndarray, np.ndarray]:
    """Points over the plate (z within +-20 mm) and three rows beyond its rim x = SIZE, 1.5-9.5
    mm out: a ridge 11 mm up, the surface running on 3 mm up and a floor 6 mm down; with their
    closed-form answer: over the plate the offset to the closest point is (0, 0, z), beyond
    the rim (d, 0, z) from the rim's edge, the normal there +z."""
    rng = np.random.default_rng(3)
    over = np.c_[rng.uniform(0.005, SIZE - 0.005, (300, 2)), rng.uniform(-0.02, 0.02, 300)]
    expect = [np.abs(over[:, 2]) <= WITHIN]
    rows = [over]
    d = np.linspace(0.0015, 0.0095, 9)
    for z in (0.011, 0.003, -0.006):
        rows.append(np.c_[SIZE + d, np.full(9, 0.05), np.full(9, z)])
        expect.append((np.hypot(d, z) <= WITHIN) & ((d <= BESIDE) | (z <= RISE)))
    return np.vstack(rows), np.concatenate(expect)


def _own(pts: np.ndarray, mesh: SurfaceMesh, up: np.ndarray = UP) -> np.ndarray:
    return own_surface(pts, mesh, up=up, within_m=WITHIN, beside_m=BESIDE, rise_m=RISE)


def test_points_over_the_plate_within_the_band_are_its_own_and_a_ridge_beyond_the_rim_is_not():
    pts, expect = _scene()
    got = _own(pts, _plate())
    np.testing.assert_array_equal(got, expect)
    # the ridge 5.5-9.5 mm beyond the rim lies within 3 tau of the mesh: distance alone (the rule
    # before) called it the region's own surface, and the tool stack was not checked against it
    ridge, own_ridge = pts[300:309], got[300:309]
    assert np.all(_plate().distance(ridge) <= WITHIN)
    assert not own_ridge[ridge[:, 0] > SIZE + BESIDE].any()
    assert own_ridge[ridge[:, 0] <= SIZE + BESIDE].all()
    assert got[309:].all()  # the surface running on and the floor: beyond the rim, not above it


def test_the_answer_does_not_change_under_a_rigid_motion():
    pts, expect = _scene()
    rot = Rotation.from_euler("xyz", [25.0, -40.0, 70.0], degrees=True)
    shift = np.array([0.3, -0.2, 0.5])
    got = _own(rot.apply(pts) + shift, _plate(rot, shift), rot.apply(UP) * 2.0)
    np.testing.assert_array_equal(got, expect)


def test_no_points_give_an_empty_mask():
    assert _own(np.empty((0, 3)), _plate()).shape == (0,)


GOOD = {"up": UP, "within_m": WITHIN, "beside_m": BESIDE, "rise_m": RISE}


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        ({"within_m": -0.001}, "within_m must be a finite length >= 0 m; got -0.001"),
        ({"beside_m": float("nan")}, "beside_m must be a finite length >= 0 m; got nan"),
        ({"rise_m": float("inf")}, "rise_m must be a finite length >= 0 m; got inf"),
        ({"up": np.zeros(3)}, r"up must be a non-zero finite \(3,\) vector; got \[0.0, 0.0, 0.0\]"),
        ({"up": np.ones(2)}, r"up must be a non-zero finite \(3,\) vector; got \[1.0, 1.0\]"),
    ],
)
def test_a_bad_length_or_up_is_refused(bad, message):
    with pytest.raises(PlanningError, match=message):
        own_surface(np.zeros((1, 3)), _plate(), **{**GOOD, **bad})


def test_bad_points_or_a_surface_without_project_are_refused():
    with pytest.raises(PlanningError, match=r"\(N, 3\)"):
        own_surface(np.zeros((4, 2)), _plate(), **GOOD)
    with pytest.raises(PlanningError, match="surface must have project"):
        own_surface(np.zeros((1, 3)), object(), **GOOD)
