"""Built-in workpieces: published sizes, region areas vs closed forms, exact ground-truth samples."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.integrate import dblquad

import workpieces
from workpieces import WorkpieceError

PUBLISHED_SIZES = {
    "box": (1.60, 0.45, 0.45),
    "chair": (0.65, 0.40, 0.25),
    "test_object": (0.28, 0.26, 0.10),
}


def _chair_top(x, y):
    u, v = x / 0.325, y / 0.2
    return 0.196 + 0.030 * (1 + 0.3 * u) * v**2 + 0.015 * u**4


def _chair_element(y, x):
    u, v = x / 0.325, y / 0.2
    zx = (0.030 * 0.3 * v**2 + 0.06 * u**3) / 0.325
    zy = 0.06 * (1 + 0.3 * u) * v / 0.2
    return math.sqrt(1 + zx**2 + zy**2)


def _freeform_element(y, x):
    a, b = x - 0.07, y - 0.065
    return math.sqrt(1 + (6 * a + 60 * a**2) ** 2 + (6 * b) ** 2)


EXPECTED_AREAS = {
    ("box", "top"): 1.60 * 0.45 - 4 * 0.10 * 0.10,
    ("box", "protectors"): 4 * (0.10 * 0.10 + 4 * 0.10 * 0.02),
    ("chair", "seat"): dblquad(_chair_element, -0.325, 0.325, -0.2, 0.2, epsrel=1e-10)[0],
    ("chair", "seat_area"): dblquad(_chair_element, -0.05, 0.25, -0.13, 0.13, epsrel=1e-10)[0],
    ("test_object", "flat_top"): 0.14 * 0.13,
    ("test_object", "slope"): 0.14 * 0.13 * math.hypot(1.0, 0.05 / 0.14),
    ("test_object", "sphere_cap"): 2 * math.pi * 0.06 * 0.04,
    ("test_object", "freeform"): dblquad(_freeform_element, 0.0, 0.14, 0.0, 0.13, epsrel=1e-10)[0],
}


@pytest.mark.parametrize("name", sorted(PUBLISHED_SIZES))
def test_mesh_bounds_match_the_published_size(name):
    wp = workpieces.get(name)
    v, _, _ = wp.mesh()
    assert wp.size_m == pytest.approx(PUBLISHED_SIZES[name], abs=1e-12)
    np.testing.assert_allclose(v.max(axis=0) - v.min(axis=0), PUBLISHED_SIZES[name], atol=1e-9)
    np.testing.assert_allclose(v.min(axis=0)[2], 0.0, atol=1e-12)  # stands on the table
    np.testing.assert_allclose(0.5 * (v.max(axis=0) + v.min(axis=0))[:2], 0.0, atol=1e-9)  # centred


@pytest.mark.parametrize(("name", "region"), sorted(EXPECTED_AREAS))
def test_region_area_matches_the_closed_form(name, region):
    assert workpieces.get(name).region_area_m2(region) == pytest.approx(
        EXPECTED_AREAS[(name, region)], rel=1e-7
    )


@functools.cache
def _sample(name: str, spacing_m: float = 0.004):
    return workpieces.get(name).sample_surface(spacing_m, seed=5)


@pytest.mark.parametrize(("name", "region"), sorted(EXPECTED_AREAS))
def test_sample_count_times_area_per_point_estimates_the_region_area(name, region):
    sample = _sample(name)
    estimate = sample.mask(region).sum() * sample.area_per_point_m2
    # Binomial error of n uniform samples: relative sd ~ 1 / sqrt(n) (n >= 900 here).
    n = EXPECTED_AREAS[(name, region)] / 0.004**2
    assert estimate == pytest.approx(EXPECTED_AREAS[(name, region)], rel=4 / math.sqrt(n))


def test_box_samples_lie_exactly_on_the_top_or_protectors():
    s = _sample("box")
    top = s.points[s.mask("top")]
    np.testing.assert_allclose(top[:, 2], 0.43, atol=1e-9)
    corner = (np.abs(top[:, 0]) > 0.70) & (np.abs(top[:, 1]) > 0.125)
    assert not corner.any()  # no target point under a protector footprint
    prot = s.points[s.mask("protectors")]
    assert prot[:, 2].min() >= 0.43 - 1e-9 and np.all(
        (np.abs(prot[:, 0]) >= 0.70 - 1e-9) & (np.abs(prot[:, 1]) >= 0.125 - 1e-9)
    )
    np.testing.assert_allclose(
        s.normals[s.mask("top")], np.tile([0, 0, 1.0], (len(top), 1)), atol=1e-12
    )


def test_box_labels_of_samples_mark_protectors_excluded():
    wp = workpieces.get("box")
    s = wp.sample_surface(0.01, seed=1)
    exact = s.labels("top")
    assert set(exact[s.mask("protectors")]) == {"excluded"}
    assert set(exact[s.mask("top")]) == {"target"}
    # The closest-point ground truth on arbitrary points agrees with the exact labels.
    np.testing.assert_array_equal(wp.labels(s.points, "top"), exact)


def test_no_samples_on_faces_resting_on_the_table_or_covered():
    for name in workpieces.names():
        wp = workpieces.get(name)
        s = _sample(name)
        assert s.points[:, 2].min() > 1e-9, name
        # A point moved 1 mm outward along its normal must be outside every part.
        probe = s.points + 1e-3 * s.normals
        for part in wp.parts:
            assert not part.contains(probe).any(), (name, part.name)


def test_surfaces_only_false_adds_the_faces_on_the_table():
    wp = workpieces.get("box")
    s = wp.sample_surface(0.01, seed=3, surfaces_only=False)
    bottom = np.abs(s.points[:, 2]) < 1e-12
    assert bottom.sum() * s.area_per_point_m2 == pytest.approx(1.60 * 0.45, rel=0.05)


def test_chair_seat_samples_lie_on_the_seat_formula_and_nest():
    s = _sample("chair")
    seat = s.points[s.mask("seat")]
    np.testing.assert_allclose(seat[:, 2], _chair_top(seat[:, 0], seat[:, 1]), atol=1e-9)
    assert np.all(s.mask("seat")[s.mask("seat_area")])  # the target lies on the smooth seat
    area = s.points[s.mask("seat_area")]
    assert (
        area[:, 0].min() >= -0.05 and area[:, 0].max() <= 0.25 and np.abs(area[:, 1]).max() <= 0.13
    )
    assert set(s.region[s.mask("seat_area")]) == {"seat_area"}  # most specific name wins


def test_test_object_samples_lie_on_their_primitives():
    s = _sample("test_object")
    np.testing.assert_allclose(s.points[s.mask("flat_top"), 2], 0.10, atol=1e-9)
    slope = s.points[s.mask("slope")]
    np.testing.assert_allclose(slope[:, 2], 0.045 + (0.05 / 0.14) * (slope[:, 0] + 0.14), atol=1e-9)
    cap = s.points[s.mask("sphere_cap")]
    np.testing.assert_allclose(np.linalg.norm(cap - [0.07, -0.065, 0.02], axis=1), 0.06, atol=1e-9)
    ff = s.points[s.mask("freeform")]
    a, b = ff[:, 0] - 0.07, ff[:, 1] - 0.065
    np.testing.assert_allclose(ff[:, 2], 0.075 + 3 * (a**2 - b**2) + 20 * a**3, atol=1e-9)


def test_smooth_surface_of_the_chair_target_is_the_whole_seat():
    wp = workpieces.get("chair")
    assert wp.smooth_surface("seat_area") == "seat"
    assert wp.smooth_surface("seat") == "seat"
    assert workpieces.get("box").smooth_surface("top") == "top"


def test_region_mask_uses_the_tolerance():
    wp = workpieces.get("box")
    pts = np.array([[0.0, 0.0, 0.433], [0.0, 0.0, 0.436], [0.75, 0.17, 0.452]])
    np.testing.assert_array_equal(wp.region_mask(pts, "top"), [True, False, False])
    np.testing.assert_array_equal(wp.region_mask(pts, "protectors"), [False, False, True])
    np.testing.assert_array_equal(wp.region_mask(pts, "top", tol_m=0.01), [True, True, False])
    np.testing.assert_array_equal(wp.labels(pts), ["target", "other", "excluded"])


def test_unknown_region_lists_the_known_regions():
    with pytest.raises(
        WorkpieceError, match=r"unknown region 'seat' of workpiece 'box'; known: top, protectors"
    ):
        workpieces.get("box").region_mask(np.zeros((1, 3)), "seat")


def test_labels_reject_an_excluded_region_as_target():
    with pytest.raises(
        WorkpieceError, match=r"unknown target region 'protectors' of workpiece 'box'; known: top"
    ):
        workpieces.get("box").labels(np.zeros((1, 3)), "protectors")


@pytest.mark.parametrize(
    ("points", "message"),
    [
        (np.zeros((4, 2)), r"points must have shape \(N, 3\); got \(4, 2\)"),
        (np.zeros(3), r"points must have shape \(N, 3\); got \(3,\)"),
        (
            np.array([[0.0, 0.0, np.nan]]),
            r"points must be finite; got 1 non-finite value \(first at row 0\)",
        ),
    ],
)
def test_region_mask_rejects_bad_points(points, message):
    with pytest.raises(WorkpieceError, match=message):
        workpieces.get("box").region_mask(points, "top")


def test_region_mask_rejects_non_positive_tolerance():
    with pytest.raises(WorkpieceError, match=r"tol_m must be a positive finite number; got 0.0"):
        workpieces.get("box").region_mask(np.zeros((1, 3)), "top", tol_m=0.0)


def test_sample_surface_rejects_bad_spacing_and_seed():
    wp = workpieces.get("box")
    with pytest.raises(
        WorkpieceError, match=r"spacing_m must be a positive finite number; got -0.01"
    ):
        wp.sample_surface(-0.01, seed=0)
    with pytest.raises(
        WorkpieceError, match=r"seed must be an int >= 0 or a numpy Generator; got 'x' \(str\)"
    ):
        wp.sample_surface(0.01, seed="x")  # type: ignore[arg-type]
